#pragma once
// The map: isotropic 3D Gaussians held as structure-of-arrays buffers.
//
// Per Gaussian: mean (3, world frame, metres), log radius (1, natural log of metres),
// colour (3, [0, 1]), opacity logit (1, opacity = sigmoid(logit)) and a semantic embedding
// of width D, chosen when the map is made (D = 0: no semantics).
// Buffers are std::vectors that grow geometrically, so adding a frame's Gaussians does not
// reallocate every frame; remove_if compacts in place and keeps the order of the survivors.
#include <cstddef>
#include <vector>

namespace hierslam {

class GaussianMap {
 public:
  explicit GaussianMap(int semantic_dims = 0);

  size_t size() const { return log_radii_.size(); }
  bool empty() const { return size() == 0; }
  int semantic_dims() const { return semantic_dims_; }
  size_t capacity() const { return log_radii_.capacity(); }

  /// Reserve room for `n` Gaussians in every buffer.
  void reserve(size_t n);
  /// Remove every Gaussian.
  void clear();
  /// Grow (new entries zero) or shrink to `n` Gaussians.
  void resize(size_t n);

  /// Append one Gaussian; `semantic` points at D values (may be null when D = 0, or to add zeros).
  void add(const float mean[3], float log_radius, const float color[3], float opacity_logit,
           const float* semantic = nullptr);
  /// Append all Gaussians of `other` (same D).
  void append(const GaussianMap& other);
  /// Remove the Gaussians whose flag is non-zero (flags.size() == size()), keeping the order of
  /// the others. Returns the number removed.
  size_t remove_if(const std::vector<unsigned char>& remove);

  // Raw buffers: means and colours are 3 floats per Gaussian, semantics D per Gaussian.
  float* means() { return means_.data(); }
  float* log_radii() { return log_radii_.data(); }
  float* colors() { return colors_.data(); }
  float* opacity_logits() { return opacity_logits_.data(); }
  float* semantics() { return semantics_.data(); }
  const float* means() const { return means_.data(); }
  const float* log_radii() const { return log_radii_.data(); }
  const float* colors() const { return colors_.data(); }
  const float* opacity_logits() const { return opacity_logits_.data(); }
  const float* semantics() const { return semantics_.data(); }

  /// Bytes of parameter storage in use (size() Gaussians, not the capacity).
  size_t parameter_bytes() const;
  /// Bytes of the semantic embeddings alone.
  size_t semantic_bytes() const;

 private:
  int semantic_dims_;
  std::vector<float> means_, log_radii_, colors_, opacity_logits_, semantics_;
};

}  // namespace hierslam
