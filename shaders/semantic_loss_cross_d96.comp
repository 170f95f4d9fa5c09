#version 450
// The hierarchical semantic loss (raster/vulkan/semantic_loss.h) with the cross term:
// L_cross and its dL/dh for D <= 96 (C = 24 vec4 registers per embedding). The body and its
// comment (what it computes, the adjoint rule) are in semantic_loss.glsl (HS_SL_CROSS_BODY).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#define HS_SL_C 24u
#define HS_SL_CROSS_BODY
#include "common.glsl"
#include "semantic_loss.glsl"
