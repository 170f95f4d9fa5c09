# Shaders compiled more than once with different defines: "name|file.comp|DEF1,DEF2=value".
# The name is what Kernel(ctx, name) asks for; a variant whose file does not exist yet is skipped.
list(APPEND HIERSLAM_SHADER_VARIANTS
  "blend_backward_cas|blend_backward.comp|HS_NO_FLOAT_ATOMICS"
  "blend_backward_records|blend_backward.comp|HS_RECORDS"
)
