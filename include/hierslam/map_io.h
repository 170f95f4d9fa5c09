#pragma once
// The map as a PLY file (docs/formats.md): binary little-endian, one vertex per Gaussian
// with float properties x y z, f_dc_0..2 = (rgb - 0.5) / 0.28209479, opacity (logit),
// scale_0..2 (log radius, three times), rot_0..3 = 1 0 0 0, then sem_0 .. sem_{D-1}.
// 3D Gaussian-splatting viewers read it as it is.
#include <string>

#include <hierslam/gaussian_map.h>

namespace hierslam {

/// `comment`, when not empty, is one more header line "comment <comment>" (one line: a newline
/// in it throws), after "comment hierslam map".
void save_map_ply(const std::string& path, const GaussianMap& map, const std::string& comment = "");
/// save_map_ply into "<path>.tmp" in the same folder, then renamed to `path`: a reader sees the
/// previous file or the new one whole, never part of one (hierslam_run --live-map's snapshot).
void save_map_ply_atomically(const std::string& path, const GaussianMap& map, const std::string& comment = "");
/// Reads a map written by save_map_ply (or any 3DGS PLY with isotropic scales: scale_0 is used).
/// Throws hierslam::Error naming the file on a missing file, a bad header or truncated data.
GaussianMap load_map_ply(const std::string& path);

}  // namespace hierslam
