# Shaders compiled more than once with different defines: "name|file.comp|DEF1,DEF2=value".
# The name is what Kernel(ctx, name) asks for; a variant whose file does not exist yet is skipped.
# Templates are .comp files compiled only as their variants, never under their own name.
set(HIERSLAM_SHADER_TEMPLATES semantic_loss_cross_registers.comp semantic_loss_head_registers.comp)
list(APPEND HIERSLAM_SHADER_VARIANTS
  "blend_backward_cas|blend_backward.comp|HS_NO_FLOAT_ATOMICS"
  "blend_backward_records|blend_backward.comp|HS_RECORDS"
  # The semantic loss's register kernels, one per embedding width (D <= 4 HS_SL_C).
  "semantic_loss_cross_d16|semantic_loss_cross_registers.comp|HS_SL_C=4u"
  "semantic_loss_cross_d32|semantic_loss_cross_registers.comp|HS_SL_C=8u"
  "semantic_loss_cross_d48|semantic_loss_cross_registers.comp|HS_SL_C=12u"
  "semantic_loss_cross_d64|semantic_loss_cross_registers.comp|HS_SL_C=16u"
  "semantic_loss_cross_d80|semantic_loss_cross_registers.comp|HS_SL_C=20u"
  "semantic_loss_cross_d96|semantic_loss_cross_registers.comp|HS_SL_C=24u"
  "semantic_loss_cross_d112|semantic_loss_cross_registers.comp|HS_SL_C=28u"
  "semantic_loss_cross_d128|semantic_loss_cross_registers.comp|HS_SL_C=32u"
  "semantic_loss_head_d16|semantic_loss_head_registers.comp|HS_SL_C=4u"
  "semantic_loss_head_d32|semantic_loss_head_registers.comp|HS_SL_C=8u"
  "semantic_loss_head_d48|semantic_loss_head_registers.comp|HS_SL_C=12u"
  "semantic_loss_head_d64|semantic_loss_head_registers.comp|HS_SL_C=16u"
  "semantic_loss_head_d80|semantic_loss_head_registers.comp|HS_SL_C=20u"
  "semantic_loss_head_d96|semantic_loss_head_registers.comp|HS_SL_C=24u"
  "semantic_loss_head_d112|semantic_loss_head_registers.comp|HS_SL_C=28u"
  "semantic_loss_head_d128|semantic_loss_head_registers.comp|HS_SL_C=32u"
)
