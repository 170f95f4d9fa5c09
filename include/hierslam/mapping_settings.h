#pragma once
// What a mapping step optimises with: the weights of its loss and the step sizes of its Adam
// groups. MappingConfig (slam.h) holds them and the map optimizers use them as they are.

namespace hierslam {

/// The mapping loss of one view:
///   depth * mean depth L1 (valid depth) + color * ((1 - ssim) L1 + ssim (1 - SSIM))
///   + semantic * L_sem (the semantic loss comes with the semantic modes).
struct MappingLossWeights {
  double depth = 1.0;
  double color = 0.5;
  double ssim = 0.2;      ///< share of (1 - SSIM) in the colour term, 0..1
  double semantic = 0.2;
};

/// Step sizes of the per-parameter Adam groups (their moments restart at every mapping step).
struct MappingLearningRates {
  double means = 1e-4;
  double colors = 2.5e-3;
  double opacity = 0.05;   ///< of the opacity logits
  double log_radii = 1e-3;
  double semantics = 0.05; ///< of the semantic embeddings
};

}  // namespace hierslam
