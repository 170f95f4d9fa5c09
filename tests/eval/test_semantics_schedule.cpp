// mIoU toy cases worked by hand, and the evaluation frame schedule.
#include <gtest/gtest.h>
#include <hierslam/error.h>
#include <hierslam/evaluation.h>

using namespace hierslam;

namespace {

ImageI32 labels(int w, int h, std::vector<int32_t> values) {
  ImageI32 im(w, h, 1);
  im.data = std::move(values);
  return im;
}

}  // namespace

TEST(Miou, PerfectPredictionIsOne) {
  const ImageI32 gt = labels(3, 2, {0, 1, 1, 2, 2, 7});
  EXPECT_DOUBLE_EQ(frame_miou(gt, gt), 1.0);
}

TEST(Miou, ToyFrameByHand) {
  // gt:   0 1 1 2      pred: 0 1 2 2
  // class 0: I 1, U 1 -> 1;  class 1: I 1, U 2 -> 1/2;  class 2: I 1, U 2 -> 1/2.
  const ImageI32 gt = labels(4, 1, {0, 1, 1, 2});
  const ImageI32 pred = labels(4, 1, {0, 1, 2, 2});
  EXPECT_DOUBLE_EQ(frame_miou(gt, pred), (1.0 + 0.5 + 0.5) / 3);
}

TEST(Miou, ClassesOnlyInThePredictionAndVoidCount) {
  // gt:   5 5 0 0      pred: 5 9 9 0
  // class 0 (void): I 1, U 2 -> 1/2;  class 5: I 1, U 2 -> 1/2;  class 9: I 0, U 2 -> 0.
  const ImageI32 gt = labels(2, 2, {5, 5, 0, 0});
  const ImageI32 pred = labels(2, 2, {5, 9, 9, 0});
  EXPECT_DOUBLE_EQ(frame_miou(gt, pred), (0.5 + 0.5 + 0.0) / 3);
}

TEST(Miou, MeanOverFrames) {
  const ImageI32 a = labels(2, 1, {1, 2});
  const ImageI32 b = labels(2, 1, {1, 1});  // vs a: class 1 I 1 U 2, class 2 I 0 U 1 -> 1/4
  EXPECT_DOUBLE_EQ(mean_iou({a, a}, {a, b}), (1.0 + 0.25) / 2);
  EXPECT_THROW(mean_iou({a}, {a, b}), Error);
  EXPECT_THROW(mean_iou({}, {}), Error);
  EXPECT_THROW(frame_miou(a, labels(1, 2, {1, 2})), Error);
}

TEST(EvalSchedule, FrameZeroAndEveryNth) {
  EXPECT_EQ(eval_frame_indices(16, 5), (std::vector<size_t>{0, 4, 9, 14}));
  EXPECT_EQ(eval_frame_indices(17, 8), (std::vector<size_t>{0, 7, 15}));
  EXPECT_EQ(eval_frame_indices(3, 1), (std::vector<size_t>{0, 1, 2}));
  EXPECT_TRUE(is_eval_frame(0, 8));
  EXPECT_FALSE(is_eval_frame(8, 8));
  EXPECT_THROW(is_eval_frame(3, 0), Error);
}
