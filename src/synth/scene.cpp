#include "synth/scene.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>

#include <hierslam/error.h>

#include "synth/object_models.h"
#include "synth/random.h"

namespace hierslam::synth {
namespace {

constexpr double kWallThickness = 0.2;  // the room's slabs reach this far outside the interior
constexpr int kTriesPerScale = 60;

// ---- Materials ---------------------------------------------------------------------------

Vec3 hsv_to_rgb(double h, double s, double v) {
  h = (h - std::floor(h)) * 6;
  const int sector = static_cast<int>(h) % 6;
  const double f = h - std::floor(h);
  const double p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  switch (sector) {
    case 0: return {v, t, p};
    case 1: return {q, v, p};
    case 2: return {p, v, t};
    case 3: return {p, q, v};
    case 4: return {t, p, v};
    default: return {v, p, q};
  }
}

Vec3 random_direction(SeededRandom& rng) {
  for (;;) {
    const Vec3 d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    if (d.squaredNorm() > 0.05 && d.squaredNorm() <= 1) return d.normalized();
  }
}

Pattern random_pattern(SeededRandom& rng) {
  static const Pattern kinds[] = {Pattern::Checkers, Pattern::Stripes, Pattern::Stripes,
                                  Pattern::Noise,    Pattern::Noise,   Pattern::Bricks,
                                  Pattern::WoodGrain, Pattern::WoodGrain};
  return kinds[rng.index(8)];
}

/// A random coloured, patterned material whose pattern period lies in [min_scale, max_scale].
Material random_material(SeededRandom& rng, double min_scale, double max_scale) {
  Material m;
  const double hue = rng.uniform();
  m.base = hsv_to_rgb(hue, rng.uniform(0.2, 0.75), rng.uniform(0.4, 0.9));
  if (rng.chance(0.5))
    m.accent = m.base * rng.uniform(0.3, 0.65);  // a darker shade of the same colour
  else
    m.accent = hsv_to_rgb(hue + rng.uniform(0.2, 0.8), rng.uniform(0.2, 0.8), rng.uniform(0.25, 0.9));
  m.pattern = random_pattern(rng);
  m.scale = std::exp(rng.uniform(std::log(min_scale), std::log(max_scale)));
  m.stripe_direction = random_direction(rng);
  m.seed = rng.next_u64();
  return m;
}

ObjectMaterials random_materials(SeededRandom& rng, double min_scale, double max_scale) {
  ObjectMaterials m;
  m.main = random_material(rng, min_scale, max_scale);
  m.second = random_material(rng, min_scale, max_scale);
  return m;
}

// ---- Room --------------------------------------------------------------------------------

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

Primitive slab(const Vec3& centre, const Vec3& half_size, int class_id, const Material& m) {
  Primitive p;
  p.shape = Shape::Box;
  p.centre = centre;
  p.half_size = half_size;
  p.class_id = class_id;
  p.material = m;
  return p;
}

/// Four walls, the floor and the ceiling as thick slabs whose inner faces bound the interior.
void add_room_surfaces(const Room& room, int wall_class, int floor_class, int ceiling_class,
                       SeededRandom& rng, std::vector<Primitive>& out) {
  const double lx = room.size_x, ly = room.size_y, h = room.height, t = kWallThickness;
  Material wall = random_material(rng, 0.15, 0.4);
  wall.base = hsv_to_rgb(rng.uniform(), rng.uniform(0.08, 0.35), rng.uniform(0.6, 0.9));
  const Vec3 wall_base = wall.base;
  const Vec3 half_x(lx / 2 + t, t / 2, h / 2 + t), half_y(t / 2, ly / 2 + t, h / 2 + t);
  const Vec3 centres[4] = {{lx / 2, -t / 2, h / 2}, {lx + t / 2, ly / 2, h / 2},
                           {lx / 2, ly + t / 2, h / 2}, {-t / 2, ly / 2, h / 2}};
  for (int side = 0; side < 4; ++side) {
    // One paint for the room, each wall its own pattern (bricks, wallpaper stripes, plaster).
    static const Pattern wall_patterns[] = {Pattern::Bricks, Pattern::Stripes, Pattern::Noise};
    wall.pattern = wall_patterns[rng.index(3)];
    wall.scale = wall.pattern == Pattern::Bricks ? rng.uniform(0.25, 0.4) : rng.uniform(0.15, 0.5);
    wall.accent = wall_base * rng.uniform(0.45, 0.7);
    wall.stripe_direction = side % 2 ? Vec3(0, 1, 0.05).normalized() : Vec3(1, 0, 0.05).normalized();
    wall.seed = rng.next_u64();
    out.push_back(slab(centres[side], side % 2 ? half_y : half_x, wall_class, wall));
  }
  Material floor = random_material(rng, 0.2, 0.45);
  floor.pattern = rng.chance(0.6) ? Pattern::WoodGrain : Pattern::Checkers;
  floor.stripe_direction = rng.chance(0.5) ? Vec3::UnitX() : Vec3::UnitY();
  out.push_back(slab({lx / 2, ly / 2, -t / 2}, {lx / 2 + t, ly / 2 + t, t / 2}, floor_class, floor));
  Material ceiling = random_material(rng, 0.3, 0.8);
  ceiling.pattern = Pattern::Noise;
  ceiling.base = Vec3::Constant(rng.uniform(0.75, 0.92));
  ceiling.accent = ceiling.base * 0.7;
  out.push_back(slab({lx / 2, ly / 2, h + t / 2}, {lx / 2 + t, ly / 2 + t, t / 2}, ceiling_class, ceiling));
}

// ---- Placement ---------------------------------------------------------------------------

/// The frame of one wall: s runs along it from `origin`, `normal` points into the room.
struct WallFrame {
  Vec3 origin, along, normal;
  double length, yaw;  // yaw turns a wall object's frame (x along, y out) onto this wall
};

std::vector<WallFrame> wall_frames(const Room& r) {
  return {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, r.size_x, 0},
          {{r.size_x, 0, 0}, {0, 1, 0}, {-1, 0, 0}, r.size_y, M_PI / 2},
          {{r.size_x, r.size_y, 0}, {-1, 0, 0}, {0, -1, 0}, r.size_x, M_PI},
          {{0, r.size_y, 0}, {0, -1, 0}, {1, 0, 0}, r.size_y, -M_PI / 2}};
}

Vec3 rotate_z(const Vec3& v, double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y(), v.z()};
}

/// The model turned by yaw and moved by t (supports are only exact for quarter turns, which is
/// all the furniture uses).
ObjectModel transformed(const ObjectModel& model, double yaw, const Vec3& t) {
  ObjectModel out = model;
  for (auto& p : out.parts) {
    p.centre = rotate_z(p.centre, yaw) + t;
    p.yaw += yaw;
  }
  for (auto& s : out.supports) {
    const Vec3 a = rotate_z({s.x0, s.y0, 0}, yaw) + t, b = rotate_z({s.x1, s.y1, 0}, yaw) + t;
    s = {std::min(a.x(), b.x()), std::min(a.y(), b.y()), std::max(a.x(), b.x()),
         std::max(a.y(), b.y()), s.z + t.z(), s.max_height};
  }
  return out;
}

/// Moves a floor model so that its footprint is centred on the origin.
void centre_footprint(ObjectModel& model) {
  const Aabb b = model_bounds(model);
  const Vec3 shift(-b.centre().x(), -b.centre().y(), 0);
  for (auto& p : model.parts) p.centre += shift;
  for (auto& s : model.supports) {
    s.x0 += shift.x(); s.x1 += shift.x(); s.y0 += shift.y(); s.y1 += shift.y();
  }
}

class Placer {
 public:
  Placer(const Room& room, SeededRandom& rng, std::vector<Primitive>& out)
      : room_(room), rng_(rng), out_(out), walls_(wall_frames(room)) {
    const double m = Clearance::keep_out_wall_margin;
    keep_out_.lo = {m, m, Clearance::keep_out_low};
    keep_out_.hi = {room.size_x - m, room.size_y - m, Clearance::keep_out_high};
  }

  const std::vector<SupportArea>& supports() const { return supports_; }

  /// Inside the room, clear of the camera's keep-out box and of everything placed so far.
  bool fits(const ObjectModel& m) const {
    const Vec3 room_hi(room_.size_x, room_.size_y, room_.height);
    for (const auto& p : m.parts) {
      const Aabb b = bounds(p);
      if ((b.lo.array() < -1e-9).any() || (b.hi.array() > room_hi.array() + 1e-9).any()) return false;
      if (b.overlaps(keep_out_, 0)) return false;
      for (const auto& o : occupied_)
        if (b.overlaps(o)) return false;
    }
    return true;
  }

  void commit(const ObjectModel& m, int class_id) {
    for (auto p : m.parts) {
      p.class_id = class_id;
      occupied_.push_back(bounds(p));
      out_.push_back(p);
    }
    for (const auto& s : m.supports)
      if (s.max_height > 0.04 && s.area() > 0.01) supports_.push_back(s);
  }

  /// Furniture against a random wall, back to the wall.
  bool place_against_wall(ObjectModel model, int class_id) {
    centre_footprint(model);
    const Aabb b = model_bounds(model);
    const double half_w = b.hi.x(), half_d = b.hi.y();
    for (int attempt = 0; attempt < kTriesPerScale; ++attempt) {
      const WallFrame& w = walls_[rng_.index(4)];
      if (w.length < 2 * half_w + 0.04) continue;
      const double s = rng_.uniform(half_w + 0.02, w.length - half_w - 0.02);
      const Vec3 t = w.origin + s * w.along + (half_d + 0.005) * w.normal;
      const ObjectModel placed = transformed(model, w.yaw + M_PI, t);
      if (fits(placed)) return commit(placed, class_id), true;
    }
    return false;
  }

  /// Furniture anywhere on the floor, turned by a quarter turn.
  bool place_free(ObjectModel model, int class_id) {
    centre_footprint(model);
    const Aabb b = model_bounds(model);
    for (int attempt = 0; attempt < kTriesPerScale; ++attempt) {
      const int quarter = rng_.index(4);
      const double hx = quarter % 2 ? b.hi.y() : b.hi.x(), hy = quarter % 2 ? b.hi.x() : b.hi.y();
      if (room_.size_x < 2 * hx + 0.1 || room_.size_y < 2 * hy + 0.1) continue;
      const Vec3 t(rng_.uniform(hx + 0.05, room_.size_x - hx - 0.05),
                   rng_.uniform(hy + 0.05, room_.size_y - hy - 0.05), 0);
      const ObjectModel placed = transformed(model, quarter * M_PI / 2, t);
      if (fits(placed)) return commit(placed, class_id), true;
    }
    return false;
  }

  /// A wall object (wall frame: x along, y out of the wall) at a random spot on a random wall.
  bool place_on_wall(const ObjectModel& model, int class_id) {
    const Aabb b = model_bounds(model);
    const double half_w = std::max(-b.lo.x(), b.hi.x());
    // Deep objects keep clear of the corners, where the next wall's objects stand.
    const double corner = b.hi.y() > 0.1 ? b.hi.y() + 0.05 : 0.05;
    for (int attempt = 0; attempt < kTriesPerScale; ++attempt) {
      const WallFrame& w = walls_[rng_.index(4)];
      const double lo = half_w + corner, hi = w.length - half_w - corner;
      if (hi <= lo) continue;
      const Vec3 t = w.origin + rng_.uniform(lo, hi) * w.along;
      const ObjectModel placed = transformed(model, w.yaw, t);
      if (fits(placed)) return commit(placed, class_id), true;
    }
    return false;
  }

  /// A ceiling object (ceiling frame: z <= 0) at a random spot; `along_y` turns it a quarter.
  bool place_on_ceiling(const ObjectModel& model, bool along_y, int class_id) {
    const Aabb b = model_bounds(model);
    const double yaw = along_y ? M_PI / 2 : 0;
    const double hx = along_y ? std::max(-b.lo.y(), b.hi.y()) : std::max(-b.lo.x(), b.hi.x());
    const double hy = along_y ? std::max(-b.lo.x(), b.hi.x()) : std::max(-b.lo.y(), b.hi.y());
    if (2 * hx > room_.size_x + 1e-9 || 2 * hy > room_.size_y + 1e-9) return false;
    // A beam spanning the room sits in the middle of that span; anything else anywhere.
    const auto coordinate = [&](double half, double size) {
      return 2 * half >= size - 1e-9 ? size / 2 : rng_.uniform(half, size - half);
    };
    for (int attempt = 0; attempt < kTriesPerScale; ++attempt) {
      const Vec3 t(coordinate(hx, room_.size_x), coordinate(hy, room_.size_y), room_.height);
      const ObjectModel placed = transformed(model, yaw, t);
      if (fits(placed)) return commit(placed, class_id), true;
    }
    return false;
  }

  /// A small object on a support (the floor included), at any angle.
  bool place_on_support(const ObjectModel& model, const std::vector<SupportArea>& choices,
                        int class_id) {
    const Aabb b = model_bounds(model);
    const double height = b.hi.z();
    double total = 0;
    for (const auto& s : choices) total += s.area();
    for (int attempt = 0; attempt < kTriesPerScale && total > 0; ++attempt) {
      double pick = rng_.uniform(0, total);
      size_t i = 0;
      while (i + 1 < choices.size() && pick >= choices[i].area()) pick -= choices[i++].area();
      const SupportArea& s = choices[i];
      if (height > s.max_height) continue;
      const double yaw = rng_.uniform(0, 2 * M_PI);
      const double c = std::abs(std::cos(yaw)), sn = std::abs(std::sin(yaw));
      const double rx = std::max(-b.lo.x(), b.hi.x()), ry = std::max(-b.lo.y(), b.hi.y());
      const double hx = c * rx + sn * ry, hy = sn * rx + c * ry;
      if (s.x1 - s.x0 < 2 * hx || s.y1 - s.y0 < 2 * hy) continue;
      const Vec3 t(rng_.uniform(s.x0 + hx, s.x1 - hx), rng_.uniform(s.y0 + hy, s.y1 - hy), s.z);
      const ObjectModel placed = transformed(model, yaw, t);
      if (fits(placed)) return commit(placed, class_id), true;
    }
    return false;
  }

 private:
  Room room_;
  SeededRandom& rng_;
  std::vector<Primitive>& out_;
  std::vector<WallFrame> walls_;
  Aabb keep_out_;
  std::vector<Aabb> occupied_;
  std::vector<SupportArea> supports_;
};

struct PendingObject {
  ClassInfo cls;
  ObjectKind kind;
  ObjectModel model;
  double footprint = 0;  // for placing big things first
};

// The objects of every class, by where they go.
struct PendingObjects {
  std::vector<PendingObject> architecture, tall, low, flat, ceiling, wall, small;
};

// Room surfaces take the classes named wall, floor and ceiling; a list without them lends its
// first unused classes so that every surface still carries a real class. Marks them used.
std::array<int, 3> surface_classes(const std::vector<ClassInfo>& drawn, std::vector<bool>& used) {
  const auto named = [&](const char* name) {
    for (size_t i = 0; i < drawn.size(); ++i)
      if (!used[i] && lower(drawn[i].name) == name) {
        used[i] = true;
        return drawn[i].id;
      }
    return -1;
  };
  std::array<int, 3> surface_class = {named("wall"), named("floor"), named("ceiling")};
  for (int& id : surface_class) {
    if (id >= 0) continue;
    id = drawn.front().id;
    for (size_t i = 0; i < drawn.size(); ++i)
      if (!used[i]) {
        used[i] = true;
        id = drawn[i].id;
        break;
      }
  }
  return surface_class;
}

// Models for every class not used yet, sorted by where they go, the biggest first in each group
// (ceiling and small objects get their models when placed).
PendingObjects pending_objects(const std::vector<ClassInfo>& drawn, const std::vector<bool>& used,
                               const Room& room, SeededRandom& rng) {
  PendingObjects g;
  for (size_t i = 0; i < drawn.size(); ++i) {
    if (used[i]) continue;
    PendingObject o{drawn[i], classify_class_name(drawn[i].name), {}, 0};
    switch (o.kind) {
      case ObjectKind::WallMounted: {
        o.model = wall_object_model(o.cls.name, room.height, rng, random_materials(rng, 0.03, 0.2));
        const Aabb b = model_bounds(o.model);
        o.footprint = b.hi.x() - b.lo.x();
        // Doors, windows and curtains shape the room: they go first, before the furniture.
        (b.hi.z() - b.lo.z() > 0.7 ? g.architecture : g.wall).push_back(std::move(o));
        break;
      }
      case ObjectKind::Ceiling: g.ceiling.push_back(std::move(o)); break;
      case ObjectKind::Small: g.small.push_back(std::move(o)); break;
      default: {
        o.model = floor_object_model(o.cls.name, o.kind, room.height, rng, random_materials(rng, 0.05, 0.3));
        const Aabb b = model_bounds(o.model);
        o.footprint = (b.hi.x() - b.lo.x()) * (b.hi.y() - b.lo.y());
        (o.kind == ObjectKind::TallFurniture ? g.tall : o.kind == ObjectKind::LowFurniture ? g.low : g.flat)
            .push_back(std::move(o));
      }
    }
  }
  for (auto* v : {&g.architecture, &g.tall, &g.low, &g.flat, &g.wall})
    std::stable_sort(v->begin(), v->end(), [](const PendingObject& a, const PendingObject& b) {
      return a.footprint > b.footprint;
    });
  return g;
}

// Many pieces of furniture in one room: the scale that shrinks them all alike so that about a
// third of the floor stays free.
double furniture_scale(const Room& room, const PendingObjects& g) {
  double furniture_area = 0;
  for (const auto* v : {&g.tall, &g.low, &g.flat})
    for (const auto& o : *v) furniture_area += o.footprint;
  const double floor_area = room.size_x * room.size_y;
  return std::clamp(std::sqrt(0.4 * floor_area / std::max(furniture_area, 1e-9)), 0.45, 1.0);
}

// Architecture, furniture (shrunk up to three times when it does not fit), ceiling and wall
// objects, in that order; what found no room is added to the small objects.
void place_large_objects(PendingObjects& g, const Room& room, Placer& placer, SeededRandom& rng) {
  std::vector<PendingObject> homeless;  // furniture that found no room: placed as small objects
  for (auto& o : g.architecture)
    if (!placer.place_on_wall(o.model, o.cls.id)) homeless.push_back(o);
  const double scale = furniture_scale(room, g);
  for (auto* group : {&g.tall, &g.low, &g.flat}) {
    for (auto& o : *group) {
      bool placed = false;
      double f = scale;
      for (int shrink = 0; shrink < 3 && !placed; ++shrink, f *= 0.75) {
        ObjectModel m = o.model;
        scale_model(m, f);
        if (o.kind == ObjectKind::TallFurniture || m.prefers_wall)
          placed = placer.place_against_wall(m, o.cls.id) ||
                   (o.kind != ObjectKind::TallFurniture && placer.place_free(m, o.cls.id));
        else
          placed = placer.place_free(m, o.cls.id) || placer.place_against_wall(m, o.cls.id);
      }
      if (!placed) homeless.push_back(o);
    }
  }
  const double max_drop = room.height - Clearance::keep_out_high - 0.02;
  for (auto& o : g.ceiling) {
    const bool along_y = rng.chance(0.5);
    const ObjectModel m = ceiling_object_model(o.cls.name, max_drop, along_y ? room.size_y : room.size_x,
                                               rng, random_materials(rng, 0.03, 0.2));
    if (!placer.place_on_ceiling(m, along_y, o.cls.id)) homeless.push_back(o);
  }
  for (auto& o : g.wall)
    if (!placer.place_on_wall(o.model, o.cls.id)) homeless.push_back(o);
  for (auto& o : homeless) g.small.push_back(o);
}

// Small objects: about half on furniture and shelves, half on the floor (the floor stops short
// of the keep-out height). Sizes shrink when the list is long.
void place_small_objects(const std::vector<PendingObject>& small, const Room& room, Placer& placer,
                         SeededRandom& rng) {
  const SupportArea floor_support{0.05, 0.05, room.size_x - 0.05, room.size_y - 0.05, 0, 0.8};
  std::vector<SupportArea> furniture_supports = placer.supports();
  double support_area = 0;
  for (const auto& s : furniture_supports) support_area += s.area();
  const double floor_area = room.size_x * room.size_y;
  const double capacity = 0.3 * floor_area + 0.6 * support_area;
  const double demand = 0.035 * static_cast<double>(small.size());
  const double size_scale = std::clamp(std::sqrt(capacity / std::max(demand, 1e-9)), 0.35, 1.0);
  for (auto& o : small) {
    // Log-uniform sizes: many small things, some bigger ones.
    double size = size_scale * std::exp(rng.uniform(std::log(0.05), std::log(0.35)));
    const ObjectMaterials mats = random_materials(rng, 0.02, 0.1);
    bool placed = false;
    for (int shrink = 0; shrink < 4 && !placed; ++shrink, size *= 0.7) {
      const ObjectModel m = small_object_model(o.cls.name, size, rng, mats);
      const bool on_furniture = !furniture_supports.empty() && rng.chance(0.55);
      placed = (on_furniture && placer.place_on_support(m, furniture_supports, o.cls.id)) ||
               placer.place_on_support(m, {floor_support}, o.cls.id) ||
               placer.place_on_wall(wall_plaque_model(size, rng, mats), o.cls.id);
    }
    if (!placed) {
      // Unreachable in practice (the room would have to be full): a 2 cm cube on the floor, so
      // that the class still appears, even if it touches its neighbours.
      ObjectModel cube = small_object_model("box", 0.02, rng, mats);
      placer.commit(transformed(cube, 0, {rng.uniform(0.1, room.size_x - 0.1),
                                          rng.uniform(0.1, room.size_y - 0.1), 0}), o.cls.id);
    }
  }
}

}  // namespace

// The random draws happen in this order (room, surfaces, models, placement); the same seed
// and class list give the same scene.
SceneLayout build_scene(const std::vector<ClassInfo>& classes, uint64_t seed) {
  std::vector<ClassInfo> drawn;
  for (const auto& c : classes)
    if (c.id != 0) drawn.push_back(c);
  if (drawn.empty()) throw Error("synthetic scene: the class list has no class besides void");

  SeededRandom rng(hash_mix(seed, 0x5CE7E));
  SceneLayout layout;
  // Bigger lists get bigger rooms (within Replica-like sizes) so that everything fits.
  const double crowd = std::clamp(static_cast<double>(drawn.size()) / 700.0, 0.0, 0.8);
  Room& room = layout.room;
  room.size_x = 5.0 + 3.0 * rng.uniform(crowd, 1.0);
  room.size_y = 4.0 + 2.0 * rng.uniform(crowd, 1.0);
  room.height = rng.uniform(2.6, 3.0);

  std::vector<bool> used(drawn.size(), false);
  const std::array<int, 3> surface = surface_classes(drawn, used);
  add_room_surfaces(room, surface[0], surface[1], surface[2], rng, layout.primitives);
  PendingObjects pending = pending_objects(drawn, used, room, rng);
  Placer placer(room, rng, layout.primitives);
  place_large_objects(pending, room, placer, rng);
  place_small_objects(pending.small, room, placer, rng);
  return layout;
}

}  // namespace hierslam::synth
