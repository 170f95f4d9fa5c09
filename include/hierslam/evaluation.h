#pragma once
// Evaluation as the papers do it (docs/method.md): trajectory error after alignment,
// image metrics on the evaluated frames, and the semantic mIoU. Metres, images in [0, 1].
// Every function checks its inputs and throws hierslam::Error naming the argument at fault.
// Results are deterministic (fixed summation order, no dependence on thread count).
#include <cstddef>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include <hierslam/image.h>
#include <hierslam/se3.h>

namespace hierslam {

// ---------------------------------------------------------------------------------------------
// Trajectories

/// The rigid transform (rotation + translation, no scale) that best maps `source` onto `target`
/// in the least-squares sense: argmin_T sum_i |target_i - T source_i|^2. Closed form of Horn /
/// Umeyama via the SVD of the cross-covariance, with the reflection case corrected so that the
/// rotation has det +1. Needs at least one point pair; with fewer than 3 non-collinear points
/// the rotation is one of many minimisers.
Mat4 align_rigid(const std::vector<Eigen::Vector3d>& source,
                 const std::vector<Eigen::Vector3d>& target);

/// Absolute trajectory error of camera centres.
struct AteResult {
  size_t frames = 0;           ///< frames compared (those with valid ground truth)
  double rmse = 0;             ///< sqrt(mean e_i^2), metres: the true RMSE
  double mean = 0;             ///< mean e_i, metres: what the reference code calls "RMSE"
  double max = 0;              ///< max e_i, metres
  /// T_align with ground-truth centre ~ T_align * estimated centre (estimate -> ground truth).
  Mat4 alignment = Mat4::Identity();
  /// e_i = |c_gt,i - T_align c_est,i| per input frame, metres; NaN for skipped frames.
  std::vector<double> errors;
};

/// ATE of `estimate` against `ground_truth`, both camera-to-world and of one length, frame i
/// against frame i. A frame is skipped when ground_truth_valid[i] is false (when given, it has
/// the same length) or when its ground-truth pose has a NaN or inf (as ScanNet's invalid poses
/// do). The estimated centres are aligned to the ground-truth ones with align_rigid over the
/// frames kept. Throws when no frame is kept or an estimated pose is not finite.
AteResult compute_ate(const std::vector<Mat4>& estimate, const std::vector<Mat4>& ground_truth,
                      const std::vector<bool>& ground_truth_valid = {});

/// Pairs (i, j) matching each query timestamp i to the nearest reference timestamp j, kept
/// when |query[i] - reference[j]| <= max_difference; ties go to the earlier reference. As the
/// `evo` tool does (its "nearest_time" association), a reference may be matched more than
/// once; pass the shorter trajectory as `query` to compare with evo. Pairs come in query order.
std::vector<std::pair<size_t, size_t>> associate_timestamps(const std::vector<double>& query,
                                                            const std::vector<double>& reference,
                                                            double max_difference);

// ---------------------------------------------------------------------------------------------
// Which frames are evaluated

/// Frame 0 and every t with (t + 1) % every == 0 (every = 5 on Replica, 8 on ScanNet).
bool is_eval_frame(size_t t, size_t every);
/// The evaluated frames among 0 .. num_frames - 1, in order.
std::vector<size_t> eval_frame_indices(size_t num_frames, size_t every);

// ---------------------------------------------------------------------------------------------
// Images (W x H x C, values in [0, 1]; depth W x H x 1 in metres)

/// Sets every channel of `image` to 0 at the pixels where `depth` is not valid (<= 0, NaN or
/// inf). The reference zeroes invalid-depth pixels this way in both the render and the
/// observation before PSNR and SSIM, so those pixels count as perfect matches.
void zero_invalid_depth(ImageF& image, const ImageF& depth);

/// PSNR in dB with peak 1: -10 log10(MSE), MSE over all pixels and channels (zeroed pixels
/// included, as the reference does). Identical images (MSE 0) give +infinity, not a capped
/// number: the caller decides how to report it (JSON has no inf; averaging frames that include
/// one gives inf).
double psnr(const ImageF& a, const ImageF& b);

/// Single-scale mean SSIM, the same definition as the loss (losses.h mean_ssim): 11x11
/// Gaussian window (sigma 1.5), "same"-size with zero padding, C1 = 0.01^2, C2 = 0.03^2,
/// mean over pixels and channels.
double ssim(const ImageF& a, const ImageF& b);

/// MS-SSIM as the reference evaluates it with the `pytorch_msssim` package (data_range 1):
/// per channel, at each of 5 scales the SSIM terms with a "valid" 11x11 Gaussian window (no
/// padding: only windows that fit in the image), the mean contrast-structure term cs at
/// scales 1-4 and the mean full SSIM at scale 5, each clamped at 0, combined as
/// prod_s term_s^weight_s with weights 0.0448, 0.2856, 0.3001, 0.2363, 0.1333 (they sum to
/// 1.0001; as in pytorch_msssim they are used as they are, not renormalised); between scales
/// a 2x2 average pool (an odd side is zero-padded by one on each side first, so the pooled
/// side is ceil(side / 2)). The result is the mean over channels.
///
/// Small images: pytorch_msssim refuses a smaller side <= 160. Here, L = the most scales
/// (up to 5) with smaller side > 10 * 2^(L-1) is used, with cs at the first L-1 scales, SSIM
/// at scale L and the first L weights renormalised to sum 1 (L = 1 gives the valid-window
/// SSIM clamped at 0). A smaller side <= 10 throws.
double ms_ssim(const ImageF& a, const ImageF& b);

/// Mean |rendered - observed| in metres over the pixels where both depths are valid (> 0 and
/// finite). (The reference code masks with observed > 0 only.) Throws when no pixel is valid.
double depth_l1(const ImageF& rendered, const ImageF& observed);

/// Why a frame cannot be scored against its render, or empty when it can: the observed depth
/// has no valid pixel (PSNR would then compare two black images), or the rendered depth is valid
/// at none of them (depth L1 has no pixel). Runs skip such frames and count them.
std::string unscorable_reason(const ImageF& rendered_depth, const ImageF& observed_depth);

// ---------------------------------------------------------------------------------------------
// Semantics (class ids per pixel, W x H x 1; 0 = void, a class like the others here)

/// One frame's mIoU as a fraction in [0, 1]: over every class id present in the ground truth
/// or the prediction (void included), IoU = |gt = c and pred = c| / |gt = c or pred = c|,
/// averaged over those classes.
double frame_miou(const ImageI32& ground_truth, const ImageI32& prediction);

/// The mean over frames of frame_miou (frame k: ground_truth[k] against prediction[k]).
double mean_iou(const std::vector<ImageI32>& ground_truth,
                const std::vector<ImageI32>& prediction);

}  // namespace hierslam
