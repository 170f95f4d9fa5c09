# One static library per layer, linked only to the layers it may use (see README "Layout"),
# so that a wrong-way include fails to link. `hierslam` is all of them together.
function(hierslam_add_layer name)
  add_library(hierslam_${name} STATIC ${ARGN})
  target_include_directories(hierslam_${name}
    PUBLIC  ${PROJECT_SOURCE_DIR}/include
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
  target_compile_options(hierslam_${name} PRIVATE -Wall -Wextra)
endfunction()

add_subdirectory(core)
add_subdirectory(raster)
add_subdirectory(io)
add_subdirectory(losses)
add_subdirectory(eval)
add_subdirectory(synth)
add_subdirectory(optim)
add_subdirectory(semantics)
add_subdirectory(train)
add_subdirectory(slam)

add_library(hierslam INTERFACE)
target_link_libraries(hierslam INTERFACE
  hierslam_core hierslam_raster hierslam_losses hierslam_eval hierslam_io hierslam_synth hierslam_optim hierslam_semantics hierslam_train hierslam_slam)
