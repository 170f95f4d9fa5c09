// The camera as the kernels that project hold it in their push constants (host:
// vk::CameraBlock in src/raster/vulkan/push_constants.h, built by camera_push()):
// p_c = world_to_camera * (p_w, 1), pinhole intrinsics, the image size.
#ifndef HS_CAMERA_GLSL
#define HS_CAMERA_GLSL

struct HsCamera {
  mat4 world_to_camera;  // column-major, [column][row]: R[r][c] = world_to_camera[c][r]
  vec4 intrinsics;       // fx, fy, cx, cy
  uvec2 size;            // width, height
  float near_plane;
  float unused;          // std430 rounds the struct up to 16 bytes
};

#endif
