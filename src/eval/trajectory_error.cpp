// Rigid alignment of point sets (Horn / Umeyama, no scale), ATE, timestamp association.
#include <hierslam/error.h>
#include <hierslam/evaluation.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

namespace hierslam {

Mat4 align_rigid(const std::vector<Eigen::Vector3d>& source,
                 const std::vector<Eigen::Vector3d>& target) {
  if (source.size() != target.size())
    throw Error("align_rigid: source has " + std::to_string(source.size()) +
                " points, target " + std::to_string(target.size()));
  if (source.empty()) throw Error("align_rigid: no point pairs");
  const double n = static_cast<double>(source.size());

  // Centroids.
  Eigen::Vector3d mu_s = Eigen::Vector3d::Zero(), mu_t = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < source.size(); ++i) {
    mu_s += source[i];
    mu_t += target[i];
  }
  mu_s /= n;
  mu_t /= n;

  // Cross-covariance Sigma = 1/n sum (t_i - mu_t)(s_i - mu_s)^T.
  Eigen::Matrix3d sigma = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < source.size(); ++i)
    sigma += (target[i] - mu_t) * (source[i] - mu_s).transpose();
  sigma /= n;

  // Sigma = U D V^T; the best rotation is R = U S V^T with S = diag(1, 1, det(U) det(V)):
  // the sign flips the weakest axis when U V^T would be a reflection (Umeyama 1991, eq. 39).
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d U = svd.matrixU(), V = svd.matrixV();
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if (U.determinant() * V.determinant() < 0) S(2, 2) = -1;
  const Eigen::Matrix3d R = U * S * V.transpose();

  Mat4 T = Mat4::Identity();
  T.topLeftCorner<3, 3>() = R;
  T.topRightCorner<3, 1>() = mu_t - R * mu_s;
  return T;
}

AteResult compute_ate(const std::vector<Mat4>& estimate, const std::vector<Mat4>& ground_truth,
                      const std::vector<bool>& ground_truth_valid) {
  if (estimate.size() != ground_truth.size())
    throw Error("compute_ate: " + std::to_string(estimate.size()) + " estimated poses but " +
                std::to_string(ground_truth.size()) + " ground-truth poses");
  if (!ground_truth_valid.empty() && ground_truth_valid.size() != ground_truth.size())
    throw Error("compute_ate: ground_truth_valid has " +
                std::to_string(ground_truth_valid.size()) + " entries for " +
                std::to_string(ground_truth.size()) + " poses");

  // Camera centres (the translation of camera-to-world) of the frames kept.
  std::vector<size_t> kept;
  std::vector<Eigen::Vector3d> est_centres, gt_centres;
  for (size_t i = 0; i < estimate.size(); ++i) {
    if (!estimate[i].allFinite())
      throw Error("compute_ate: estimated pose " + std::to_string(i) + " has a NaN or inf");
    const bool valid = (ground_truth_valid.empty() || ground_truth_valid[i]) &&
                       ground_truth[i].allFinite();
    if (!valid) continue;
    kept.push_back(i);
    est_centres.push_back(estimate[i].topRightCorner<3, 1>());
    gt_centres.push_back(ground_truth[i].topRightCorner<3, 1>());
  }
  if (kept.empty()) throw Error("compute_ate: no frame has a valid ground-truth pose");

  AteResult result;
  result.frames = kept.size();
  result.alignment = align_rigid(est_centres, gt_centres);
  result.errors.assign(estimate.size(), std::numeric_limits<double>::quiet_NaN());
  const Eigen::Matrix3d R = result.alignment.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = result.alignment.topRightCorner<3, 1>();
  double sum = 0, sum_sq = 0;
  for (size_t k = 0; k < kept.size(); ++k) {
    const double e = (gt_centres[k] - (R * est_centres[k] + t)).norm();
    result.errors[kept[k]] = e;
    sum += e;
    sum_sq += e * e;
    result.max = std::max(result.max, e);
  }
  result.mean = sum / kept.size();
  result.rmse = std::sqrt(sum_sq / kept.size());
  return result;
}

std::vector<std::pair<size_t, size_t>> associate_timestamps(const std::vector<double>& query,
                                                            const std::vector<double>& reference,
                                                            double max_difference) {
  if (!(max_difference >= 0))
    throw Error("associate_timestamps: max_difference must be >= 0");
  // Reference indices in time order (stable: equal stamps keep file order), for binary search.
  std::vector<size_t> order(reference.size());
  std::iota(order.begin(), order.end(), size_t(0));
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return reference[a] < reference[b]; });

  std::vector<std::pair<size_t, size_t>> pairs;
  for (size_t i = 0; i < query.size(); ++i) {
    const double t = query[i];
    // First reference stamp > t; the nearest is it or the one before it.
    const auto upper = std::upper_bound(order.begin(), order.end(), t,
                                        [&](double v, size_t j) { return v < reference[j]; });
    bool found = false;
    size_t best = 0;
    double best_diff = 0;
    if (upper != order.begin()) {  // the latest stamp <= t wins ties
      best = *(upper - 1);
      best_diff = t - reference[best];
      found = true;
    }
    if (upper != order.end() && (!found || reference[*upper] - t < best_diff)) {
      best = *upper;
      best_diff = reference[best] - t;
      found = true;
    }
    if (found && best_diff <= max_difference) pairs.emplace_back(i, best);
  }
  return pairs;
}

}  // namespace hierslam
