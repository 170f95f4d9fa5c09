#pragma once
// The map as a PLY file (docs/formats.md): binary little-endian, one vertex per Gaussian
// with float properties x y z, f_dc_0..2 = (rgb - 0.5) / 0.28209479, opacity (logit),
// scale_0..2 (log radius, three times), rot_0..3 = 1 0 0 0, then sem_0 .. sem_{D-1}.
// 3D Gaussian-splatting viewers read it as it is.
#include <string>

#include <hierslam/gaussian_map.h>

namespace hierslam {

void save_map_ply(const std::string& path, const GaussianMap& map);
/// Reads a map written by save_map_ply (or any 3DGS PLY with isotropic scales: scale_0 is used).
/// Throws hierslam::Error naming the file on a missing file, a bad header or truncated data.
GaussianMap load_map_ply(const std::string& path);

}  // namespace hierslam
