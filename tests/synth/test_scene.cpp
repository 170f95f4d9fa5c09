#include <gtest/gtest.h>

#include <hierslam/class_list.h>

#include "synth/object_models.h"
#include "synth/scene.h"
#include "synth_test_util.h"
#include "test_support.h"

using namespace hierslam;
using namespace hierslam::synth;
using hierslam::testing::class_ids_in;

namespace {

std::set<int> drawn_ids(const std::vector<ClassInfo>& classes) {
  std::set<int> ids;
  for (const auto& c : classes)
    if (c.id != 0) ids.insert(c.id);
  return ids;
}

}  // namespace

TEST(SynthScene, EveryReplicaClassAppears) {
  const auto classes = builtin_replica_classes();
  for (const uint64_t seed : {1, 2, 3, 42}) {
    const SceneLayout layout = build_scene(classes, seed);
    EXPECT_EQ(class_ids_in(layout), drawn_ids(classes)) << "seed " << seed;
  }
}

TEST(SynthScene, EveryClassOfALongListAppears) {
  const auto classes = hierslam::testing::long_class_list(549);
  const SceneLayout layout = build_scene(classes, 7);
  EXPECT_EQ(class_ids_in(layout), drawn_ids(classes));
}

TEST(SynthScene, EveryScanNetRawClassAppears) {
  HIERSLAM_REQUIRE_SHARED_DATA(data);
  const auto classes = read_class_list(data + "/labels/scannetv2-labels.combined.tsv");
  ASSERT_EQ(classes.size(), 550u);  // 549 raw ids and void
  const SceneLayout layout = build_scene(classes, 1);
  EXPECT_EQ(class_ids_in(layout), drawn_ids(classes));
}

TEST(SynthScene, RoomSurfacesCarryTheirClasses) {
  const auto classes = builtin_replica_classes();
  const SceneLayout layout = build_scene(classes, 5);
  const Room& r = layout.room;
  EXPECT_GE(r.size_x, 5.0);
  EXPECT_LE(r.size_x, 8.0);
  EXPECT_GE(r.size_y, 4.0);
  EXPECT_LE(r.size_y, 6.0);
  EXPECT_GE(r.height, 2.6);
  EXPECT_LE(r.height, 3.0);
  const int wall = hierslam::testing::class_id_named(classes, "wall");
  const int floor = hierslam::testing::class_id_named(classes, "floor");
  const int ceiling = hierslam::testing::class_id_named(classes, "ceiling");
  for (int i = 0; i < 4; ++i) EXPECT_EQ(layout.primitives[i].class_id, wall);
  EXPECT_EQ(layout.primitives[4].class_id, floor);
  EXPECT_EQ(layout.primitives[5].class_id, ceiling);
  // Nothing else is labelled as a room surface, and nothing is void.
  for (size_t i = 6; i < layout.primitives.size(); ++i) {
    EXPECT_NE(layout.primitives[i].class_id, wall);
    EXPECT_NE(layout.primitives[i].class_id, 0);
  }
}

TEST(SynthScene, ObjectsStayInsideTheRoomAndOutOfTheCameraSpace) {
  const SceneLayout layout = build_scene(hierslam::testing::long_class_list(300), 3);
  const Room& r = layout.room;
  const double m = Clearance::keep_out_wall_margin;
  for (size_t i = 6; i < layout.primitives.size(); ++i) {
    const Aabb b = bounds(layout.primitives[i]);
    EXPECT_GE(b.lo.minCoeff(), -1e-9);
    EXPECT_LE(b.hi.x(), r.size_x + 1e-9);
    EXPECT_LE(b.hi.y(), r.size_y + 1e-9);
    EXPECT_LE(b.hi.z(), r.height + 1e-9);
    const bool in_keep_out = b.hi.x() > m && b.lo.x() < r.size_x - m && b.hi.y() > m &&
                             b.lo.y() < r.size_y - m && b.hi.z() > Clearance::keep_out_low &&
                             b.lo.z() < Clearance::keep_out_high;
    EXPECT_FALSE(in_keep_out) << "primitive " << i << " of class " << layout.primitives[i].class_id;
  }
}

TEST(SynthScene, ListWithoutRoomNamesStillLabelsEverything) {
  const std::vector<ClassInfo> classes{{0, "void"}, {4, "chair"}, {9, "mug"}};
  const SceneLayout layout = build_scene(classes, 1);
  EXPECT_EQ(class_ids_in(layout), (std::set<int>{4, 9}));
}

TEST(SynthScene, SameSeedSameScene) {
  const auto classes = builtin_replica_classes();
  const SceneLayout a = build_scene(classes, 11), b = build_scene(classes, 11), c = build_scene(classes, 12);
  ASSERT_EQ(a.primitives.size(), b.primitives.size());
  for (size_t i = 0; i < a.primitives.size(); ++i) {
    EXPECT_EQ(a.primitives[i].centre, b.primitives[i].centre);
    EXPECT_EQ(a.primitives[i].class_id, b.primitives[i].class_id);
  }
  EXPECT_NE(a.room.size_x, c.room.size_x);
}

TEST(SynthScene, ClassNamesSortIntoKinds) {
  EXPECT_EQ(classify_class_name("tv-stand"), ObjectKind::LowFurniture);
  EXPECT_EQ(classify_class_name("tv-screen"), ObjectKind::WallMounted);
  EXPECT_EQ(classify_class_name("wall-plug"), ObjectKind::WallMounted);
  EXPECT_EQ(classify_class_name("wall-cabinet"), ObjectKind::WallMounted);
  EXPECT_EQ(classify_class_name("base-cabinet"), ObjectKind::LowFurniture);
  EXPECT_EQ(classify_class_name("table-runner"), ObjectKind::Small);
  EXPECT_EQ(classify_class_name("tablet"), ObjectKind::Small);
  EXPECT_EQ(classify_class_name("light switch"), ObjectKind::WallMounted);
  EXPECT_EQ(classify_class_name("ceiling light"), ObjectKind::Ceiling);
  EXPECT_EQ(classify_class_name("Kitchen Cabinets"), ObjectKind::TallFurniture);
  EXPECT_EQ(classify_class_name("rug"), ObjectKind::FlatOnFloor);
  EXPECT_EQ(classify_class_name("exercise-ball"), ObjectKind::Small);
}

// Beams hang from the ceiling, pictures and switches touch a wall, tables stand on the floor.
TEST(SynthScene, ObjectsSitWhereTheirKindGoes) {
  const auto classes = builtin_replica_classes();
  for (const uint64_t seed : {1, 2, 3, 4, 5, 6}) {
    const SceneLayout layout = build_scene(classes, seed);
    const Room& r = layout.room;
    const auto extent_of = [&](const char* name) {
      const int id = hierslam::testing::class_id_named(classes, name);
      Aabb box;
      for (const auto& p : layout.primitives)
        if (p.class_id == id) box.grow(bounds(p));
      return box;
    };
    const Aabb beam = extent_of("beam"), table = extent_of("table");
    EXPECT_NEAR(beam.hi.z(), r.height, 1e-9) << "seed " << seed;
    EXPECT_NEAR(table.lo.z(), 0, 1e-9) << "seed " << seed;
    for (const char* on_wall : {"picture", "switch", "door", "window"}) {
      const Aabb b = extent_of(on_wall);
      const double gap = std::min({b.lo.x(), b.lo.y(), r.size_x - b.hi.x(), r.size_y - b.hi.y()});
      EXPECT_NEAR(gap, 0, 1e-9) << on_wall << ", seed " << seed;
    }
  }
}
