#include <hierslam/error.h>
#include <hierslam/map_init.h>

#include <cmath>
#include <string>
#include <vector>

namespace hierslam {
namespace {

// SplitMix64: a counter-based generator, so value k needs no state from values before it.
uint64_t splitmix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

float uniform01(uint64_t seed, uint64_t counter) {
  return float(splitmix64(seed * 0x2545f4914f6cdd1dull + counter) >> 40) * (1.0f / 16777216.0f);
}

}  // namespace

size_t add_gaussians_from_depth(GaussianMap& map, const ImageF& color, const ImageF& depth,
                                const Intrinsics& k, const Mat4& camera_to_world,
                                const ImageU8* mask, uint64_t seed, const ImageI32* labels,
                                const ClassTree* tree) {
  const int W = depth.width, H = depth.height;
  if (depth.channels != 1 || color.width != W || color.height != H || color.channels != 3)
    throw Error("add_gaussians_from_depth: colour " + std::to_string(color.width) + "x" +
                std::to_string(color.height) + "x" + std::to_string(color.channels) +
                " and depth " + std::to_string(W) + "x" + std::to_string(H) + "x" +
                std::to_string(depth.channels) + " do not match");
  if (k.width != W || k.height != H)
    throw Error("add_gaussians_from_depth: intrinsics are for " + std::to_string(k.width) + "x" +
                std::to_string(k.height) + ", images are " + std::to_string(W) + "x" + std::to_string(H));
  if (mask && (mask->width != W || mask->height != H))
    throw Error("add_gaussians_from_depth: mask size differs from the depth image");
  if (bool(labels) != bool(tree))
    throw Error("add_gaussians_from_depth: seeding the embeddings from labels needs both the label image and the tree");
  if (labels && (labels->width != W || labels->height != H || labels->channels != 1))
    throw Error("add_gaussians_from_depth: the label image is " + std::to_string(labels->width) + "x" +
                std::to_string(labels->height) + "x" + std::to_string(labels->channels) + ", depth is " +
                std::to_string(W) + "x" + std::to_string(H) + "x1");
  if (tree && tree->dims() != map.semantic_dims())
    throw Error("add_gaussians_from_depth: tree '" + tree->name() + "' codes " + std::to_string(tree->dims()) +
                " semantic dims, the map holds " + std::to_string(map.semantic_dims()));

  const Eigen::Matrix3d R = camera_to_world.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = camera_to_world.topRightCorner<3, 1>();
  const double mean_focal = 0.5 * (k.fx + k.fy);
  const int D = map.semantic_dims();
  std::vector<float> sem(D);
  // Each class's code (ClassTree::encode), made once rather than per pixel.
  std::vector<std::vector<float>> class_codes;
  if (tree)
    for (const TreeClass& c : tree->classes()) class_codes.push_back(tree->encode(c.id));
  size_t added = 0;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const float z = depth.at(u, v);
      if (!(z > 0.f) || (mask && !mask->at(u, v))) continue;
      const Eigen::Vector3d pc((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z);
      const Eigen::Vector3d pw = R * pc + t;
      const float mean[3] = {float(pw.x()), float(pw.y()), float(pw.z())};
      const float rgb[3] = {color.at(u, v, 0), color.at(u, v, 1), color.at(u, v, 2)};
      const uint64_t pixel = uint64_t(v) * W + u;
      const int k = tree ? tree->class_index(labels->at(u, v)) : -1;
      if (k >= 0) {
        sem = class_codes[size_t(k)];
      } else {
        for (int d = 0; d < D; ++d) sem[d] = uniform01(seed, pixel * uint64_t(D) + d);
      }
      map.add(mean, std::log(float(z / mean_focal)), rgb, 0.f, D ? sem.data() : nullptr);
      ++added;
    }
  return added;
}

}  // namespace hierslam
