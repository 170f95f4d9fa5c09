// SLAM on the real ICL-NUIM living-room sample of ../shared/data (skipped when absent): the
// first 12 frames at half resolution with the fast profile, against its reference trajectory.
#include <gtest/gtest.h>

#include <hierslam/run.h>

#include "test_support.h"

using namespace hierslam;

TEST(RealSequence, IclLivingRoomFirstFrames) {
  HIERSLAM_REQUIRE_SHARED_DATA(data);
  SlamConfig config = load_slam_config(std::string(HIERSLAM_SOURCE_DIR) + "/configs/icl_fast.json");
  config.downscale = 0.5;
  config.checkpoint_every = 0;
  DatasetOptions options;
  options.downscale = config.downscale;
  options.max_frames = 12;
  options.load_labels = false;
  const auto dataset = open_dataset("icl", data, "icl_nuim_livingroom1", options);
  RunOptions run;
  run.out_dir = hierslam::testing::scratch_dir("icl-run").string();
  const RunMetrics m = run_slam(*dataset, config, run);
  std::printf("ICL living room, 12 frames at 320x240: ATE RMSE %.3f cm, PSNR %.2f dB, %.2f s/frame\n",
              m.values.at("ate_rmse_cm"), m.values.at("psnr_db"), m.values.at("seconds_per_frame"));
  EXPECT_LT(m.values.at("ate_rmse_cm"), 2.0);
  EXPECT_GT(m.values.at("psnr_db"), 18.0);
  EXPECT_EQ(m.values.at("tracking_failures"), 0.0);
}
