// Stage 8: sum each Gaussian's per-slot records in slot order (a fixed order: the result does
// not depend on threads; its semantic rows, where its slots have them, likewise), then chain
// through the projection to the map parameters, and reduce the camera-space gradients to the
// pose twist in fixed chunks.
#include <algorithm>
#include <cmath>

#include "raster/cpu/pipeline.h"
#include "raster/cpu/vjp.h"

namespace hierslam::cpu {

template <typename S>
void project_backward(const GaussianView<S>& g, const Projected<S>& proj, const TileBins& bins,
                      const CameraParams<S>& cam, const BlendRecords<S>& records,
                      ParamGradients<S>& out, int threads) {
  const size_t N = g.count;
  const int D = g.semantic_dims;
  const int DR = records.semantic_dims;  // D, or 0 without a semantic gradient (zero then)
  out.means.assign(3 * N, S(0));
  out.log_radii.assign(N, S(0));
  out.colors.assign(3 * N, S(0));
  out.opacity_logits.assign(N, S(0));
  out.semantics.assign(size_t(D) * N, S(0));
  std::vector<double> dpc_all(3 * N, 0.0);  // dL/dp_c per Gaussian, for the pose

#pragma omp parallel num_threads(threads)
  {
    std::vector<S> sum(kRecordFixed), sum_sem(static_cast<size_t>(DR));
#pragma omp for schedule(static)
    for (long long ii = 0; ii < static_cast<long long>(N); ++ii) {
      const size_t i = static_cast<size_t>(ii);
      if (!proj.tiles_touched[i]) continue;
      std::fill(sum.begin(), sum.end(), S(0));
      std::fill(sum_sem.begin(), sum_sem.end(), S(0));
      for (uint64_t slot = bins.offsets[i]; slot < bins.offsets[i + 1]; ++slot) {
        const S* r = &records.fixed[slot * kRecordFixed];
        for (int k = 0; k < kRecordFixed; ++k) sum[k] += r[k];
        if (!DR || records.semantic_row[slot] == kNoSemanticRow) continue;
        const S* rs = &records.semantics[size_t(records.semantic_row[slot]) * size_t(DR)];
        for (int d = 0; d < DR; ++d) sum_sem[d] += rs[d];
      }
      for (int ch = 0; ch < 3; ++ch) out.colors[3 * i + ch] = sum[kRecordColor + ch];
      for (int d = 0; d < DR; ++d) out.semantics[size_t(D) * i + d] = sum_sem[d];
      out.opacity_logits[i] = vjp::sigmoid(proj.opacity[i], sum[kRecordOpacity]);

      const S x = proj.p_cam[3 * i], y = proj.p_cam[3 * i + 1], z = proj.p_cam[3 * i + 2];
      const S r = std::exp(g.log_radii[i]);
      const S iz = S(1) / z;
      const EwaPoint<S> e = ewa_point(cam, x, y, z);
      const S j00 = cam.fx * iz, j02 = -cam.fx * e.x * iz * iz;
      const S j11 = cam.fy * iz, j12 = -cam.fy * e.y * iz * iz;

      S dcov[3];
      vjp::conic_from_cov2d(&proj.conic[3 * i], &sum[kRecordConic], dcov);
      S dj00, dj02, dj11, dj12, dr2;
      vjp::ewa_cov2d(r * r, j00, j02, j11, j12, dcov, dj00, dj02, dj11, dj12, dr2);
      // r^2 = exp(2 l): d(r^2)/dl = 2 r^2
      out.log_radii[i] = dr2 * S(2) * r * r;

      S dpc[3] = {S(0), S(0), sum[kRecordDepth]};  // the depth channel blends z directly
      vjp::projection_jacobian(cam.fx, cam.fy, e, z, dj00, dj02, dj11, dj12, dpc);
      vjp::pinhole(cam.fx, cam.fy, x, y, z, sum[kRecordMean2d], sum[kRecordMean2d + 1], dpc);
      vjp::rigid_transform(cam.R, dpc, &out.means[3 * i]);
      for (int k = 0; k < 3; ++k) dpc_all[3 * i + k] = double(dpc[k]);
    }
  }

  // Pose: fixed chunks summed in order, in double, whatever the thread count.
  constexpr size_t kChunk = 4096;
  const size_t chunks = (N + kChunk - 1) / kChunk;
  std::vector<double> partial(6 * chunks, 0.0);
#pragma omp parallel for num_threads(threads) schedule(static)
  for (long long cc = 0; cc < static_cast<long long>(chunks); ++cc) {
    const size_t c = static_cast<size_t>(cc);
    for (size_t i = c * kChunk; i < std::min(N, (c + 1) * kChunk); ++i) {
      if (!proj.tiles_touched[i]) continue;
      const double pc[3] = {double(proj.p_cam[3 * i]), double(proj.p_cam[3 * i + 1]),
                            double(proj.p_cam[3 * i + 2])};
      vjp::left_twist(pc, &dpc_all[3 * i], &partial[6 * c]);
    }
  }
  for (int k = 0; k < 6; ++k) out.pose[k] = 0;
  for (size_t c = 0; c < chunks; ++c)
    for (int k = 0; k < 6; ++k) out.pose[k] += partial[6 * c + k];
}

template void project_backward<float>(const GaussianView<float>&, const Projected<float>&,
                                      const TileBins&, const CameraParams<float>&,
                                      const BlendRecords<float>&, ParamGradients<float>&, int);
template void project_backward<double>(const GaussianView<double>&, const Projected<double>&,
                                       const TileBins&, const CameraParams<double>&,
                                       const BlendRecords<double>&, ParamGradients<double>&, int);

}  // namespace hierslam::cpu
