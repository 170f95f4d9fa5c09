// SynthScene: the public face of the generator; it holds the scene, its BVH and the
// trajectory, and renders through the ray caster.
#include <hierslam/error.h>
#include <hierslam/synth.h>

#include "synth/bvh.h"
#include "synth/raycaster.h"
#include "synth/scene.h"
#include "synth/trajectory.h"

namespace hierslam {

namespace {

void check_options(const SynthOptions& o) {
  constexpr int kMinSide = 8, kMaxSide = 16384;
  if (o.width < kMinSide || o.width > kMaxSide || o.height < kMinSide || o.height > kMaxSide)
    throw Error("synthetic sequence: image size " + std::to_string(o.width) + "x" +
                std::to_string(o.height) + " is out of range (each side " +
                std::to_string(kMinSide) + ".." + std::to_string(kMaxSide) + ")");
  if (o.frames < 1) throw Error("synthetic sequence: frames must be at least 1, got " + std::to_string(o.frames));
}

}  // namespace

struct SynthScene::Impl {
  SynthOptions options;
  synth::SceneLayout layout;
  synth::Bvh bvh;  // refers to layout.primitives: Impl lives on the heap and never moves
  synth::Trajectory trajectory;

  explicit Impl(const SynthOptions& o)
      : options(with_classes(o)),
        layout(synth::build_scene(options.classes, options.seed)),
        bvh(layout.primitives),
        trajectory(layout.room, options.seed) {}

  static SynthOptions with_classes(SynthOptions o) {
    check_options(o);
    if (o.classes.empty()) o.classes = builtin_replica_classes();
    return o;
  }
};

SynthScene::SynthScene(const SynthOptions& options) : impl_(std::make_unique<Impl>(options)) {}
SynthScene::~SynthScene() = default;
SynthScene::SynthScene(SynthScene&&) noexcept = default;
SynthScene& SynthScene::operator=(SynthScene&&) noexcept = default;

const SynthOptions& SynthScene::options() const { return impl_->options; }

const std::vector<ClassInfo>& SynthScene::classes() const { return impl_->options.classes; }

Intrinsics SynthScene::intrinsics() const {
  // Replica's 1200x680 camera has fx = fy = 600 = width / 2: a 90 degree horizontal view.
  Intrinsics k;
  k.width = impl_->options.width;
  k.height = impl_->options.height;
  k.fx = k.fy = k.width / 2.0;
  k.cx = (k.width - 1) / 2.0;
  k.cy = (k.height - 1) / 2.0;
  return k;
}

Mat4 SynthScene::camera_to_world(int frame) const {
  return impl_->trajectory.camera_to_world(static_cast<double>(frame));
}

SynthView SynthScene::render(int frame) const { return render_pose(camera_to_world(frame)); }

Frame SynthScene::frame(int frame) const {
  SynthView v = render(frame);
  Frame f;
  f.index = frame;
  f.timestamp = frame;
  f.color = std::move(v.color);
  f.depth = std::move(v.depth);
  f.labels = std::move(v.labels);
  f.gt_camera_to_world = v.camera_to_world;
  f.intrinsics = intrinsics();
  return f;
}

SynthView SynthScene::render_pose(const Mat4& camera_to_world) const {
  return synth::cast_rays(impl_->layout.primitives, impl_->bvh, intrinsics(), camera_to_world);
}

}  // namespace hierslam
