#include "synth/object_models.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <initializer_list>

namespace hierslam::synth {
namespace {

// ---- Names -------------------------------------------------------------------------------

/// Lower-case words of a class name ("Base-Cabinet" -> base, cabinet).
std::vector<std::string> words_of(const std::string& name) {
  std::vector<std::string> words;
  std::string word;
  for (const char ch : name) {
    if (std::isalnum(static_cast<unsigned char>(ch))) {
      word += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    } else if (!word.empty()) {
      words.push_back(word);
      word.clear();
    }
  }
  if (!word.empty()) words.push_back(word);
  return words;
}

/// True when one of the words is one of the keywords, or its plural.
bool has_word(const std::vector<std::string>& words, std::initializer_list<const char*> keywords) {
  for (const auto& w : words)
    for (const char* k : keywords) {
      const std::string key = k;
      if (w == key || w == key + "s" || w == key + "es") return true;
    }
  return false;
}

// ---- Parts -------------------------------------------------------------------------------

Primitive box_part(const Vec3& centre, const Vec3& size, const Material& m) {
  Primitive p;
  p.shape = Shape::Box;
  p.centre = centre;
  p.half_size = 0.5 * size;
  p.material = m;
  return p;
}

Primitive cylinder_part(const Vec3& centre, double radius, double length, int axis,
                        const Material& m) {
  Primitive p;
  p.shape = Shape::Cylinder;
  p.centre = centre;
  p.radius = radius;
  p.half_length = 0.5 * length;
  p.axis = axis;
  p.material = m;
  return p;
}

Primitive sphere_part(const Vec3& centre, double radius, const Material& m) {
  Primitive p;
  p.shape = Shape::Sphere;
  p.centre = centre;
  p.radius = radius;
  p.material = m;
  return p;
}

/// A box standing on the floor with its footprint centred on the origin.
Primitive floor_box(double w, double d, double h, const Material& m) {
  return box_part({0, 0, h / 2}, {w, d, h}, m);
}

SupportArea top_of(double w, double d, double z, double max_height) {
  return {-w / 2, -d / 2, w / 2, d / 2, z, max_height};
}

// ---- Furniture ---------------------------------------------------------------------------

ObjectModel table(SeededRandom& rng, const ObjectMaterials& mat, double height) {
  ObjectModel m;
  const double top = rng.uniform(0.03, 0.05);
  if (rng.chance(0.3)) {  // round table on a central column
    const double r = rng.uniform(0.35, 0.6);
    m.parts.push_back(cylinder_part({0, 0, height - top / 2}, r, top, 2, mat.main));
    m.parts.push_back(cylinder_part({0, 0, (height - top) / 2}, 0.04, height - top, 2, mat.second));
    m.parts.push_back(cylinder_part({0, 0, 0.015}, 0.25 * r + 0.1, 0.03, 2, mat.second));
    const double s = r / std::sqrt(2.0);  // the square inside the disc holds objects
    m.supports.push_back({-s, -s, s, s, height, 0.35});
    return m;
  }
  const double w = rng.uniform(0.9, 1.6), d = rng.uniform(0.6, 0.9), leg = rng.uniform(0.04, 0.07);
  m.parts.push_back(box_part({0, 0, height - top / 2}, {w, d, top}, mat.main));
  for (const double sx : {-1.0, 1.0})
    for (const double sy : {-1.0, 1.0})
      m.parts.push_back(box_part({sx * (w / 2 - leg), sy * (d / 2 - leg), (height - top) / 2},
                                 {leg, leg, height - top}, mat.second));
  m.supports.push_back(top_of(w, d, height, 0.35));
  return m;
}

ObjectModel bed(SeededRandom& rng, const ObjectMaterials& mat) {
  ObjectModel m;
  const double w = rng.uniform(0.9, 1.8), d = rng.uniform(1.9, 2.1);
  const double base = rng.uniform(0.25, 0.35), mattress = rng.uniform(0.18, 0.24);
  const double board = rng.uniform(0.85, 1.1);
  m.parts.push_back(floor_box(w, d - 0.06, base, mat.main));
  m.parts.back().centre.y() -= 0.03;
  m.parts.push_back(box_part({0, -0.03, base + mattress / 2}, {w - 0.04, d - 0.1, mattress}, mat.second));
  m.parts.push_back(box_part({0, d / 2 - 0.03, board / 2}, {w, 0.06, board}, mat.main));
  m.supports.push_back({-w / 2 + 0.02, -d / 2 + 0.02, w / 2 - 0.02, d / 2 - 0.1, base + mattress, 0.3});
  m.prefers_wall = true;
  return m;
}

ObjectModel sofa(SeededRandom& rng, const ObjectMaterials& mat) {
  ObjectModel m;
  const double w = rng.uniform(1.5, 2.2), d = rng.uniform(0.8, 0.95);
  const double seat = rng.uniform(0.4, 0.46), back_h = rng.uniform(0.8, 0.95), arm_h = rng.uniform(0.55, 0.65);
  const double arm = 0.15, back = 0.2;
  m.parts.push_back(box_part({0, -back / 2, seat / 2}, {w - 2 * arm, d - back, seat}, mat.main));
  m.parts.push_back(box_part({0, d / 2 - back / 2, back_h / 2}, {w, back, back_h}, mat.main));
  for (const double sx : {-1.0, 1.0})
    m.parts.push_back(box_part({sx * (w / 2 - arm / 2), -back / 2, arm_h / 2}, {arm, d - back, arm_h}, mat.second));
  m.supports.push_back({-w / 2 + arm, -d / 2, w / 2 - arm, d / 2 - back, seat, 0.25});
  m.prefers_wall = true;
  return m;
}

ObjectModel chair(SeededRandom& rng, const ObjectMaterials& mat, bool bench) {
  ObjectModel m;
  const double w = bench ? rng.uniform(0.9, 1.5) : rng.uniform(0.42, 0.52);
  const double d = bench ? rng.uniform(0.35, 0.45) : rng.uniform(0.42, 0.52);
  const double seat = rng.uniform(0.42, 0.48), slab = 0.05, leg = 0.04;
  m.parts.push_back(box_part({0, 0, seat - slab / 2}, {w, d, slab}, mat.main));
  for (const double sx : {-1.0, 1.0})
    for (const double sy : {-1.0, 1.0})
      m.parts.push_back(box_part({sx * (w / 2 - leg), sy * (d / 2 - leg), (seat - slab) / 2},
                                 {leg, leg, seat - slab}, mat.second));
  if (!bench) {
    const double back_h = rng.uniform(0.85, 0.95);
    m.parts.push_back(box_part({0, d / 2 - 0.02, (seat + back_h) / 2}, {w, 0.04, back_h - seat}, mat.main));
  }
  m.supports.push_back({-w / 2, -d / 2, w / 2, d / 2 - (bench ? 0 : 0.04), seat, 0.3});
  return m;
}

ObjectModel stool(SeededRandom& rng, const ObjectMaterials& mat) {
  ObjectModel m;
  const double r = rng.uniform(0.16, 0.22), h = rng.uniform(0.45, 0.7);
  m.parts.push_back(cylinder_part({0, 0, h - 0.025}, r, 0.05, 2, mat.main));
  m.parts.push_back(cylinder_part({0, 0, (h - 0.05) / 2}, 0.035, h - 0.05, 2, mat.second));
  m.parts.push_back(cylinder_part({0, 0, 0.01}, r * 0.8, 0.02, 2, mat.second));
  return m;
}

ObjectModel plant(SeededRandom& rng, const ObjectMaterials& mat) {
  ObjectModel m;
  const double pot_r = rng.uniform(0.12, 0.22), pot_h = rng.uniform(0.2, 0.35);
  const double leaves = rng.uniform(0.22, 0.38);
  m.parts.push_back(cylinder_part({0, 0, pot_h / 2}, pot_r, pot_h, 2, mat.second));
  m.parts.push_back(sphere_part({0, 0, pot_h + leaves * 0.8}, leaves, mat.main));
  m.parts.push_back(sphere_part({leaves * 0.4, leaves * 0.2, pot_h + leaves * 1.3}, leaves * 0.6, mat.main));
  return m;
}

ObjectModel toilet(SeededRandom& rng, const ObjectMaterials& mat) {
  ObjectModel m;
  const double bowl_r = rng.uniform(0.18, 0.21);
  m.parts.push_back(cylinder_part({0, -0.08, 0.2}, bowl_r, 0.4, 2, mat.main));
  m.parts.push_back(box_part({0, 0.2, 0.4}, {0.42, 0.18, 0.8}, mat.main));
  m.supports.push_back({-0.2, 0.12, 0.2, 0.28, 0.8, 0.25});
  m.prefers_wall = true;
  return m;
}

ObjectModel sink(SeededRandom& rng, const ObjectMaterials& mat) {
  ObjectModel m;
  const double w = rng.uniform(0.5, 0.9), d = rng.uniform(0.42, 0.5), h = rng.uniform(0.8, 0.88);
  m.parts.push_back(floor_box(w, d, h, mat.second));
  m.parts.push_back(cylinder_part({0, -0.03, h + 0.05}, std::min(w, d) * 0.38, 0.1, 2, mat.main));
  m.supports.push_back({-w / 2, d / 2 - 0.1, w / 2, d / 2, h, 0.3});
  m.prefers_wall = true;
  return m;
}

ObjectModel bike(SeededRandom& rng, const ObjectMaterials& mat) {
  ObjectModel m;
  const double r = rng.uniform(0.3, 0.35);
  for (const double sy : {-1.0, 1.0})
    m.parts.push_back(cylinder_part({0, sy * 0.52, r}, r, 0.04, 0, mat.second));
  m.parts.push_back(box_part({0, 0, r + 0.2}, {0.05, 1.0, 0.06}, mat.main));
  m.parts.push_back(box_part({0, -0.35, r + 0.3}, {0.45, 0.04, 0.04}, mat.main));
  return m;
}

/// Plain boxes: cabinets, nightstands, dressers, bathtubs, appliances, unknown furniture.
ObjectModel cabinet(const Vec3& size, const ObjectMaterials& mat, double max_on_top, bool wall) {
  ObjectModel m;
  m.parts.push_back(floor_box(size.x(), size.y(), size.z(), mat.main));
  // A door panel on the front in the second material, so the box is not one plain block.
  m.parts.push_back(box_part({0, -size.y() / 2 - 0.005, size.z() * 0.5},
                             {size.x() * 0.9, 0.01, size.z() * 0.8}, mat.second));
  m.supports.push_back(top_of(size.x(), size.y(), size.z(), max_on_top));
  m.prefers_wall = wall;
  return m;
}

ObjectModel shelf_unit(SeededRandom& rng, const ObjectMaterials& mat) {
  ObjectModel m;
  const double w = rng.uniform(0.7, 1.2), d = rng.uniform(0.3, 0.4), h = rng.uniform(1.3, 2.0);
  const double board = 0.025;
  const int levels = 3 + rng.index(3);
  m.parts.push_back(box_part({-w / 2 + board / 2, 0, h / 2}, {board, d, h}, mat.main));
  m.parts.push_back(box_part({w / 2 - board / 2, 0, h / 2}, {board, d, h}, mat.main));
  m.parts.push_back(box_part({0, d / 2 - 0.005, h / 2}, {w - 2 * board, 0.01, h}, mat.second));
  const double gap = (h - board) / levels;
  for (int i = 0; i <= levels; ++i) {
    const double z = i * gap;  // bottom of board i
    m.parts.push_back(box_part({0, -0.005, z + board / 2}, {w - 2 * board, d - 0.01, board}, mat.main));
    const double room_above = (i < levels ? gap - board : 0.3) - 0.02;
    m.supports.push_back({-w / 2 + board, -d / 2, w / 2 - board, d / 2 - 0.01, z + board, room_above});
  }
  m.prefers_wall = true;
  return m;
}

ObjectModel floor_lamp(SeededRandom& rng, const ObjectMaterials& mat) {
  ObjectModel m;
  const double h = rng.uniform(1.3, 1.6), shade_r = rng.uniform(0.15, 0.22);
  m.parts.push_back(cylinder_part({0, 0, 0.015}, 0.15, 0.03, 2, mat.main));
  m.parts.push_back(cylinder_part({0, 0, h / 2}, 0.015, h, 2, mat.main));
  m.parts.push_back(cylinder_part({0, 0, h + 0.12}, shade_r, 0.24, 2, mat.second));
  m.prefers_wall = true;
  return m;
}

ObjectModel pillar(SeededRandom& rng, const ObjectMaterials& mat, double room_height) {
  ObjectModel m;
  if (rng.chance(0.5)) {
    const double r = rng.uniform(0.15, 0.25);
    m.parts.push_back(cylinder_part({0, 0, room_height / 2}, r, room_height, 2, mat.main));
  } else {
    const double s = rng.uniform(0.3, 0.45);
    m.parts.push_back(floor_box(s, s, room_height, mat.main));
  }
  m.prefers_wall = true;
  return m;
}

ObjectModel stairs(SeededRandom& rng, const ObjectMaterials& mat) {
  ObjectModel m;
  const int steps = 3 + rng.index(3);
  const double w = rng.uniform(0.8, 1.0), run = 0.28, rise = 0.18;
  const double depth = steps * run;
  for (int i = 0; i < steps; ++i) {  // step i is i+1 rises tall, the tallest against the wall
    const double h = (i + 1) * rise;
    m.parts.push_back(box_part({0, -depth / 2 + (i + 0.5) * run, h / 2}, {w, run, h},
                               i % 2 ? mat.main : mat.second));
  }
  m.prefers_wall = true;
  return m;
}

ObjectModel rug(SeededRandom& rng, const ObjectMaterials& mat, bool small_mat) {
  ObjectModel m;
  const double w = small_mat ? rng.uniform(0.5, 0.9) : rng.uniform(0.9, 2.0);
  const double d = small_mat ? rng.uniform(0.4, 0.6) : rng.uniform(0.7, 1.5);
  m.parts.push_back(floor_box(w, d, rng.uniform(0.008, 0.02), mat.main));
  return m;
}

}  // namespace

// ---- Kinds -------------------------------------------------------------------------------

ObjectKind classify_class_name(const std::string& name) {
  const auto w = words_of(name);
  // The order matters: the first rule that matches wins ("tv-stand" is a stand, not a tv;
  // "light switch" a switch, not a light; "table-runner" a small thing, not a table).
  if (has_word(w, {"runner", "coaster", "organizer", "chopping", "keyboard", "laptop", "tablet",
                   "mouse", "remote", "phone", "monitor", "desktop", "utensil", "ball", "towel",
                   "paper", "cloth", "clothing", "small"}))
    return ObjectKind::Small;
  if (has_word(w, {"rug", "mat", "carpet", "doormat", "bathmat"})) return ObjectKind::FlatOnFloor;
  if (has_word(w, {"stand", "nightstand", "base"})) return ObjectKind::LowFurniture;
  if (has_word(w, {"switch", "plug", "socket", "outlet", "thermostat", "wall"}))
    return ObjectKind::WallMounted;
  if (has_word(w, {"beam", "pipe", "chandelier", "fan", "light", "sprinkler", "detector", "ceiling"}))
    return ObjectKind::Ceiling;
  if (has_word(w, {"picture", "painting", "poster", "frame", "photo", "window", "door", "vent",
                   "panel", "blinds", "blind", "curtain", "clock", "mirror", "whiteboard",
                   "blackboard", "board", "sign", "logo", "radiator", "handrail", "rail",
                   "calendar", "map", "screen", "tv", "television", "bulletin", "shade", "hanging",
                   "art"}))
    return ObjectKind::WallMounted;
  if (has_word(w, {"wardrobe", "closet", "bookshelf", "bookcase", "shelf", "shelves", "refrigerator",
                   "fridge", "pillar", "column", "cabinet", "locker", "lamp", "stair", "shower",
                   "stall", "major", "cupboard", "armoire", "ladder"}))
    return ObjectKind::TallFurniture;
  if (has_word(w, {"table", "desk", "bed", "sofa", "couch", "chair", "armchair", "bench", "stool",
                   "ottoman", "counter", "countertop", "bathtub", "tub", "toilet", "beanbag",
                   "base", "dresser", "piano", "plant", "sink", "bike", "bicycle", "crib", "cart",
                   "washer", "dishwasher", "oven", "stove", "treadmill"}))
    return ObjectKind::LowFurniture;
  return ObjectKind::Small;
}

// ---- Builders ----------------------------------------------------------------------------

ObjectModel floor_object_model(const std::string& name, ObjectKind kind, double room_height,
                               SeededRandom& rng, const ObjectMaterials& mat) {
  const auto w = words_of(name);
  if (kind == ObjectKind::FlatOnFloor) return rug(rng, mat, !has_word(w, {"rug", "carpet"}));
  if (kind == ObjectKind::TallFurniture) {
    if (has_word(w, {"shelf", "shelves", "bookshelf", "bookcase", "rack"})) return shelf_unit(rng, mat);
    if (has_word(w, {"lamp"})) return floor_lamp(rng, mat);
    if (has_word(w, {"pillar", "column"})) return pillar(rng, mat, room_height);
    if (has_word(w, {"stair", "ladder"})) return stairs(rng, mat);
    if (has_word(w, {"refrigerator", "fridge", "major"}))
      return cabinet({rng.uniform(0.6, 0.9), rng.uniform(0.6, 0.7), rng.uniform(1.6, 1.9)}, mat, 0.3, true);
    if (has_word(w, {"wardrobe", "closet", "locker", "armoire", "shower", "stall"}))
      return cabinet({rng.uniform(0.8, 1.5), rng.uniform(0.5, 0.68), rng.uniform(1.8, 2.2)}, mat, 0.3, true);
    return cabinet({rng.uniform(0.5, 1.2), rng.uniform(0.4, 0.6), rng.uniform(0.9, 1.9)}, mat, 0.3, true);
  }
  // Low furniture.
  if (has_word(w, {"coffee", "end", "side"}) && has_word(w, {"table"}))
    return table(rng, mat, rng.uniform(0.4, 0.5));
  if (has_word(w, {"counter", "countertop", "kitchen"}) && !has_word(w, {"table"}))
    return cabinet({rng.uniform(1.0, 2.0), rng.uniform(0.55, 0.65), rng.uniform(0.88, 0.92)}, mat, 0.3, true);
  if (has_word(w, {"table", "desk"})) return table(rng, mat, rng.uniform(0.7, 0.78));
  if (has_word(w, {"bed", "crib"})) return bed(rng, mat);
  if (has_word(w, {"sofa", "couch"})) return sofa(rng, mat);
  if (has_word(w, {"chair", "armchair"})) return chair(rng, mat, false);
  if (has_word(w, {"bench"})) return chair(rng, mat, true);
  if (has_word(w, {"stool", "ottoman", "beanbag"})) return stool(rng, mat);
  if (has_word(w, {"plant"})) return plant(rng, mat);
  if (has_word(w, {"toilet"})) return toilet(rng, mat);
  if (has_word(w, {"sink"})) return sink(rng, mat);
  if (has_word(w, {"bike", "bicycle"})) return bike(rng, mat);
  if (has_word(w, {"bathtub", "tub"}))
    return cabinet({rng.uniform(1.5, 1.7), rng.uniform(0.7, 0.8), rng.uniform(0.5, 0.6)}, mat, 0.2, true);
  if (has_word(w, {"nightstand"}))
    return cabinet({rng.uniform(0.4, 0.5), rng.uniform(0.38, 0.45), rng.uniform(0.5, 0.6)}, mat, 0.35, true);
  if (has_word(w, {"stand"}))
    return cabinet({rng.uniform(0.8, 1.5), rng.uniform(0.35, 0.45), rng.uniform(0.45, 0.6)}, mat, 0.35, true);
  if (has_word(w, {"dresser", "base", "washer", "dishwasher", "oven", "stove"}))
    return cabinet({rng.uniform(0.6, 1.3), rng.uniform(0.45, 0.6), rng.uniform(0.8, 0.92)}, mat, 0.3, true);
  return cabinet({rng.uniform(0.4, 1.0), rng.uniform(0.4, 0.8), rng.uniform(0.4, 0.9)}, mat, 0.3, rng.chance(0.5));
}

ObjectModel wall_object_model(const std::string& name, double wall_height, SeededRandom& rng,
                              const ObjectMaterials& mat) {
  const auto w = words_of(name);
  ObjectModel m;
  // A flat panel on the wall: width along the wall, thickness out of it, bottom at z0.
  const auto panel = [&](double width, double height, double thickness, double z0, const Material& mt) {
    m.parts.push_back(box_part({0, thickness / 2, z0 + height / 2}, {width, thickness, height}, mt));
  };
  if (has_word(w, {"switch", "thermostat"})) {
    panel(rng.uniform(0.07, 0.09), rng.uniform(0.07, 0.09), 0.012, rng.uniform(1.05, 1.25), mat.main);
  } else if (has_word(w, {"plug", "socket", "outlet"})) {
    panel(0.07, rng.uniform(0.045, 0.07), 0.012, rng.uniform(0.25, 0.4), mat.main);
  } else if (has_word(w, {"door"})) {
    const double dw = rng.uniform(0.8, 0.95), dh = std::min(rng.uniform(2.0, 2.1), wall_height - 0.2);
    panel(dw, dh, 0.03, 0, mat.main);
    m.parts.push_back(sphere_part({dw / 2 - 0.08, 0.05, 1.0}, 0.03, mat.second));
  } else if (has_word(w, {"window"})) {
    const double ww = rng.uniform(0.8, 1.6), z0 = rng.uniform(0.8, 1.0);
    const double wh = std::min(rng.uniform(0.9, 1.3), wall_height - 0.2 - z0);
    panel(ww, wh, 0.03, z0, mat.main);
    m.parts.push_back(box_part({0, 0.04, z0 + wh / 2}, {ww - 0.1, 0.02, wh - 0.1}, mat.second));
  } else if (has_word(w, {"curtain", "blinds", "blind", "shade"})) {
    const double ch = std::min(rng.uniform(1.2, 2.0), wall_height - 0.35);
    panel(rng.uniform(0.5, 1.5), ch, rng.uniform(0.04, 0.08), wall_height - 0.15 - ch, mat.main);
  } else if (has_word(w, {"clock"})) {
    const double r = rng.uniform(0.1, 0.2);
    const double z = std::min(rng.uniform(1.8, 2.1), wall_height - 0.3);
    m.parts.push_back(cylinder_part({0, 0.02, z}, r, 0.04, 1, mat.main));
    m.parts.push_back(box_part({0, 0.045, z + r * 0.3}, {0.01, 0.01, r * 0.6}, mat.second));
  } else if (has_word(w, {"tv", "television", "screen"})) {
    panel(rng.uniform(0.8, 1.4), rng.uniform(0.5, 0.8), rng.uniform(0.04, 0.06), rng.uniform(1.0, 1.2), mat.main);
  } else if (has_word(w, {"vent"})) {
    const double vh = rng.uniform(0.12, 0.25);
    panel(rng.uniform(0.25, 0.5), vh, 0.015, rng.chance(0.5) ? wall_height - 0.3 - vh : 0.15, mat.main);
  } else if (has_word(w, {"radiator"})) {
    panel(rng.uniform(0.6, 1.2), rng.uniform(0.45, 0.6), rng.uniform(0.08, 0.1), 0.12, mat.main);
  } else if (has_word(w, {"handrail", "rail"})) {
    const double len = rng.uniform(1.0, 2.2), z = rng.uniform(0.85, 1.0);
    m.parts.push_back(cylinder_part({0, 0.07, z}, rng.uniform(0.02, 0.03), len, 0, mat.main));
    for (const double sx : {-0.4, 0.4})
      m.parts.push_back(box_part({sx * len, 0.025, z}, {0.02, 0.05, 0.02}, mat.second));
  } else if (has_word(w, {"cabinet", "shelf", "cupboard"})) {
    const double ch = rng.uniform(0.5, 0.75), z0 = std::min(rng.uniform(1.45, 1.6), wall_height - 0.1 - ch);
    const double cw = rng.uniform(0.6, 1.0), cd = rng.uniform(0.28, 0.35);
    panel(cw, ch, cd, z0, mat.main);
    m.parts.push_back(box_part({0, cd + 0.005, z0 + ch / 2}, {cw * 0.9, 0.01, ch * 0.8}, mat.second));
    m.supports.push_back({-cw / 2, 0, cw / 2, cd, z0 + ch, std::min(0.3, wall_height - z0 - ch - 0.02)});
  } else if (has_word(w, {"logo", "sign"})) {
    panel(rng.uniform(0.1, 0.4), rng.uniform(0.08, 0.3), 0.01, rng.uniform(1.4, 2.0), mat.main);
  } else {
    // Pictures, posters, boards, mirrors and anything else "on the wall": a framed panel.
    const double pw = rng.uniform(0.25, 1.0), ph = rng.uniform(0.2, 0.8);
    const double z0 = std::min(rng.uniform(1.0, 1.5), wall_height - 0.3 - ph);
    panel(pw, ph, 0.02, z0, mat.second);
    m.parts.push_back(box_part({0, 0.025, z0 + ph / 2}, {pw - 0.06, 0.01, ph - 0.06}, mat.main));
  }
  return m;
}

ObjectModel ceiling_object_model(const std::string& name, double max_drop, double room_span,
                                 SeededRandom& rng, const ObjectMaterials& mat) {
  const auto w = words_of(name);
  ObjectModel m;
  if (has_word(w, {"beam"})) {
    const double bw = rng.uniform(0.15, 0.3), bh = std::min(rng.uniform(0.15, 0.3), max_drop);
    m.parts.push_back(box_part({0, 0, -bh / 2}, {room_span, bw, bh}, mat.main));
  } else if (has_word(w, {"pipe"})) {
    const double r = rng.uniform(0.03, 0.06), len = rng.uniform(1.0, std::max(1.0, room_span * 0.8));
    m.parts.push_back(cylinder_part({0, 0, -r - 0.05}, r, len, 0, mat.main));
    for (const double sx : {-0.4, 0.4})
      m.parts.push_back(box_part({sx * len, 0, -0.025}, {0.03, 0.03, 0.05}, mat.second));
  } else if (has_word(w, {"fan"})) {
    const double rod = std::min(0.3, max_drop - 0.1), blade = rng.uniform(0.4, 0.6);
    m.parts.push_back(cylinder_part({0, 0, -rod / 2}, 0.02, rod, 2, mat.second));
    m.parts.push_back(cylinder_part({0, 0, -rod - 0.04}, 0.1, 0.08, 2, mat.main));
    m.parts.push_back(box_part({0, 0, -rod - 0.02}, {2 * blade, 0.12, 0.015}, mat.main));
    m.parts.push_back(box_part({0, 0, -rod - 0.02}, {0.12, 2 * blade, 0.015}, mat.main));
  } else if (has_word(w, {"sprinkler", "detector"})) {
    m.parts.push_back(cylinder_part({0, 0, -0.02}, rng.uniform(0.04, 0.07), 0.04, 2, mat.main));
  } else {
    // Lamps, lights, chandeliers: a shade on a cord, or a flat ceiling light.
    if (rng.chance(0.5) && max_drop > 0.35) {
      const double shade = std::min(rng.uniform(0.12, 0.22), (max_drop - 0.1) / 2);
      const double cord = rng.uniform(0.05, max_drop - 2 * shade - 0.02);
      m.parts.push_back(cylinder_part({0, 0, -cord / 2}, 0.008, cord, 2, mat.second));
      if (rng.chance(0.5))
        m.parts.push_back(sphere_part({0, 0, -cord - shade}, shade, mat.main));
      else
        m.parts.push_back(cylinder_part({0, 0, -cord - 0.1}, shade, 0.2, 2, mat.main));
    } else {
      m.parts.push_back(cylinder_part({0, 0, -0.04}, rng.uniform(0.15, 0.3), 0.08, 2, mat.main));
    }
  }
  return m;
}

ObjectModel small_object_model(const std::string& name, double size, SeededRandom& rng,
                               const ObjectMaterials& mat) {
  const auto w = words_of(name);
  ObjectModel m;
  const auto aspect = [&] { return rng.uniform(0.5, 1.0); };
  if (has_word(w, {"ball", "globe", "orange", "apple"})) {
    const double r = has_word(w, {"exercise"}) ? rng.uniform(0.25, 0.33) : size / 2;
    m.parts.push_back(sphere_part({0, 0, r}, r, mat.main));
  } else if (has_word(w, {"bottle", "cup", "mug", "can", "vase", "pot", "bin", "basket", "candle",
                          "jar", "bucket", "glass", "kettle"})) {
    const double r = size * 0.3, h = size * rng.uniform(0.8, 1.6);
    m.parts.push_back(cylinder_part({0, 0, h / 2}, r, h, 2, mat.main));
    if (has_word(w, {"bottle", "vase"}))
      m.parts.push_back(cylinder_part({0, 0, h + h * 0.15}, r * 0.35, h * 0.3, 2, mat.second));
  } else if (has_word(w, {"book", "laptop", "tablet", "keyboard", "plate", "board", "paper",
                          "towel", "cloth", "clothing", "blanket", "comforter", "magazine",
                          "runner", "coaster", "mat"})) {
    const double h = size * rng.uniform(0.05, 0.2);
    m.parts.push_back(floor_box(size, size * aspect(), h, mat.main));
  } else {
    switch (rng.index(10)) {
      case 0: case 1: case 2: case 3:
        m.parts.push_back(floor_box(size * aspect(), size * aspect(), size * aspect(), mat.main));
        break;
      case 4: case 5: {
        const double r = size * 0.5 * aspect(), h = size * rng.uniform(0.4, 1.4);
        m.parts.push_back(cylinder_part({0, 0, h / 2}, r, h, 2, mat.main));
        break;
      }
      case 6:
        m.parts.push_back(sphere_part({0, 0, size * 0.5}, size * 0.5, mat.main));
        break;
      case 7: {  // lying cylinder
        const double r = size * 0.25 * aspect();
        m.parts.push_back(cylinder_part({0, 0, r}, r, size, 0, mat.main));
        break;
      }
      case 8: {  // box with a knob on top
        const double h = size * aspect();
        m.parts.push_back(floor_box(size, size * aspect(), h, mat.main));
        m.parts.push_back(sphere_part({0, 0, h + size * 0.15}, size * 0.15, mat.second));
        break;
      }
      default: {  // cylinder with a lid
        const double r = size * 0.4, h = size * aspect();
        m.parts.push_back(cylinder_part({0, 0, h / 2}, r, h, 2, mat.main));
        m.parts.push_back(cylinder_part({0, 0, h + 0.01}, r * 1.1, 0.02, 2, mat.second));
        break;
      }
    }
  }
  return m;
}

ObjectModel wall_plaque_model(double size, SeededRandom& rng, const ObjectMaterials& mat) {
  ObjectModel m;
  const double h = size * rng.uniform(0.5, 1.0);
  m.parts.push_back(box_part({0, 0.01, rng.uniform(0.4, 2.0) + h / 2}, {size, 0.02, h}, mat.main));
  return m;
}

void scale_model(ObjectModel& model, double f) {
  for (auto& p : model.parts) {
    p.centre *= f;
    p.half_size *= f;
    p.radius *= f;
    p.half_length *= f;
  }
  for (auto& s : model.supports) {
    s.x0 *= f; s.y0 *= f; s.x1 *= f; s.y1 *= f; s.z *= f; s.max_height *= f;
  }
}

Aabb model_bounds(const ObjectModel& model) {
  Aabb box;
  for (const auto& p : model.parts) box.grow(bounds(p));
  return box;
}

}  // namespace hierslam::synth
