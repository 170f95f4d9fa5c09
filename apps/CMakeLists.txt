# Thin command-line front ends: parse arguments, call the library, print.
function(hierslam_add_app name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE hierslam)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
endfunction()
