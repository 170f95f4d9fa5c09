#version 450
// The hierarchical semantic loss (raster/vulkan/semantic_loss.h) with the cross term:
// L_cross and its dL/dh for D <= 4 C with C vec4 registers per embedding: C = 32 (D <= 128) here;
// shaders/variants.cmake compiles this file again as semantic_loss_cross_d16 .. _d112 with
// HS_SL_C = 4 .. 28. The body and its comment (what it computes, the adjoint rule) are in
// semantic_loss.glsl (HS_SL_CROSS_BODY).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#ifndef HS_SL_C
#define HS_SL_C 32u
#endif
#define HS_SL_CROSS_BODY
#include "common.glsl"
#include "semantic_loss.glsl"
