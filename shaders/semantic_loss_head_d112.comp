#version 450
// The hierarchical semantic loss (raster/vulkan/semantic_loss.h) with the cross term:
// F's gradient dL/dW, dL/db for D <= 112 (C = 28 vec4 registers per embedding). The body and its
// comment (what it computes, the adjoint rule) are in semantic_loss.glsl (HS_SL_HEAD_BODY).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#define HS_SL_C 28u
#define HS_SL_HEAD_BODY
#include "common.glsl"
#include "semantic_loss.glsl"
