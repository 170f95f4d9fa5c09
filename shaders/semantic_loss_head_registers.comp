#version 450
// The hierarchical semantic loss (train/vulkan/semantic_loss.h) with the cross term:
// F's gradient dL/dW, dL/db for D <= 4 C with C vec4 registers per embedding. A template:
// shaders/variants.cmake compiles it once per width, as semantic_loss_head_d16 .. _d128 with
// HS_SL_C = 4 .. 32, and never on its own. The body and its comment (what it computes, the adjoint rule) are in
// semantic_loss.glsl (HS_SL_HEAD_BODY).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#ifndef HS_SL_C
#error "HS_SL_C (vec4 registers per embedding) is set by shaders/variants.cmake"
#endif
#define HS_SL_HEAD_BODY
#include "common.glsl"
#include "semantic_loss.glsl"
