hierslam_add_layer(raster
  cpu/project.cpp
  cpu/bin.cpp
  cpu/radix_sort.cpp
  cpu/blend_forward.cpp
  cpu/semantic_rows.cpp
  cpu/blend_backward.cpp
  cpu/blend_dispatch.cpp
  cpu/blend_rows_sse2.cpp
  cpu/project_backward.cpp
  cpu/pose_jacobian.cpp
  cpu/pipeline.cpp
  cpu/cpu_rasterizer.cpp
  factory.cpp)
target_link_libraries(hierslam_raster PUBLIC hierslam_core PRIVATE OpenMP::OpenMP_CXX)

# The Vulkan backend (src/raster/vulkan/, shaders/): the loader is opened at run time (dlopen),
# so only the headers are needed to build it.
if(HIERSLAM_WITH_VULKAN)
  include(${PROJECT_SOURCE_DIR}/cmake/HierslamShaders.cmake)
  file(GLOB hierslam_vulkan_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/vulkan/*.cpp)
  target_sources(hierslam_raster PRIVATE ${hierslam_vulkan_sources})
  target_include_directories(hierslam_raster PRIVATE ${Vulkan_INCLUDE_DIRS})
  target_compile_definitions(hierslam_raster PUBLIC HIERSLAM_WITH_VULKAN=1)
  target_link_libraries(hierslam_raster PRIVATE ${CMAKE_DL_LIBS} glm::glm)
  hierslam_embed_shaders(hierslam_raster)
endif()

# The float blends are compiled once per instruction set and chosen at run time, so one binary
# runs everywhere and uses AVX-512 or AVX2 where the processor has them. Both of these contract
# multiply-adds into FMA (4 % faster with AVX2); SSE2 has no FMA. The variants therefore agree
# within float rounding, not bit for bit (tests/raster: every variant against the reference).
set_source_files_properties(cpu/blend_rows_sse2.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-Wno-psabi")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_sources(hierslam_raster PRIVATE cpu/blend_rows_avx2.cpp cpu/blend_rows_avx512.cpp)
  set_source_files_properties(cpu/blend_rows_avx2.cpp PROPERTIES
    COMPILE_OPTIONS "-mavx2;-mfma;-ffp-contract=fast;-Wno-psabi")
  set_source_files_properties(cpu/blend_rows_avx512.cpp PROPERTIES
    COMPILE_OPTIONS "-mavx512f;-mavx512vl;-mavx512dq;-mavx512bw;-mavx2;-mfma;-ffp-contract=fast;-Wno-psabi")
  target_compile_definitions(hierslam_raster PRIVATE HS_HAVE_X86_VARIANTS=1)
endif()
