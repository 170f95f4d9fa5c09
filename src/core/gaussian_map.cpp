#include <hierslam/error.h>
#include <hierslam/gaussian_map.h>

#include <algorithm>
#include <string>

namespace hierslam {

GaussianMap::GaussianMap(int semantic_dims) : semantic_dims_(semantic_dims) {
  if (semantic_dims < 0)
    throw Error("GaussianMap: semantic width must be >= 0, got " + std::to_string(semantic_dims));
}

void GaussianMap::reserve(size_t n) {
  means_.reserve(3 * n);
  log_radii_.reserve(n);
  colors_.reserve(3 * n);
  opacity_logits_.reserve(n);
  semantics_.reserve(static_cast<size_t>(semantic_dims_) * n);
}

void GaussianMap::clear() { resize(0); }

void GaussianMap::resize(size_t n) {
  means_.resize(3 * n, 0.f);
  log_radii_.resize(n, 0.f);
  colors_.resize(3 * n, 0.f);
  opacity_logits_.resize(n, 0.f);
  semantics_.resize(static_cast<size_t>(semantic_dims_) * n, 0.f);
}

void GaussianMap::add(const float mean[3], float log_radius, const float color[3],
                      float opacity_logit, const float* semantic) {
  means_.insert(means_.end(), mean, mean + 3);
  log_radii_.push_back(log_radius);
  colors_.insert(colors_.end(), color, color + 3);
  opacity_logits_.push_back(opacity_logit);
  if (semantic)
    semantics_.insert(semantics_.end(), semantic, semantic + semantic_dims_);
  else
    semantics_.resize(semantics_.size() + semantic_dims_, 0.f);
}

void GaussianMap::append(const GaussianMap& other) {
  if (other.semantic_dims_ != semantic_dims_)
    throw Error("GaussianMap::append: semantic widths differ (" + std::to_string(semantic_dims_) +
                " vs " + std::to_string(other.semantic_dims_) + ")");
  means_.insert(means_.end(), other.means_.begin(), other.means_.end());
  log_radii_.insert(log_radii_.end(), other.log_radii_.begin(), other.log_radii_.end());
  colors_.insert(colors_.end(), other.colors_.begin(), other.colors_.end());
  opacity_logits_.insert(opacity_logits_.end(), other.opacity_logits_.begin(),
                         other.opacity_logits_.end());
  semantics_.insert(semantics_.end(), other.semantics_.begin(), other.semantics_.end());
}

size_t GaussianMap::remove_if(const std::vector<unsigned char>& remove) {
  if (remove.size() != size())
    throw Error("GaussianMap::remove_if: " + std::to_string(remove.size()) + " flags for " +
                std::to_string(size()) + " Gaussians");
  const size_t D = static_cast<size_t>(semantic_dims_);
  size_t kept = 0;
  for (size_t i = 0; i < remove.size(); ++i) {
    if (remove[i]) continue;
    if (kept != i) {
      std::copy_n(&means_[3 * i], 3, &means_[3 * kept]);
      log_radii_[kept] = log_radii_[i];
      std::copy_n(&colors_[3 * i], 3, &colors_[3 * kept]);
      opacity_logits_[kept] = opacity_logits_[i];
      if (D) std::copy_n(&semantics_[D * i], D, &semantics_[D * kept]);
    }
    ++kept;
  }
  const size_t removed = size() - kept;
  resize(kept);  // shrinking keeps the capacity: no reallocation
  return removed;
}

size_t GaussianMap::parameter_bytes() const {
  return sizeof(float) * (means_.size() + log_radii_.size() + colors_.size() +
                          opacity_logits_.size() + semantics_.size());
}

size_t GaussianMap::semantic_bytes() const { return sizeof(float) * semantics_.size(); }

}  // namespace hierslam
