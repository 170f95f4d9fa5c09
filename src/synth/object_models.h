#pragma once
// What each class looks like: a class name is sorted into a kind by its words ("tv-stand" is
// furniture, "wall-plug" sits on a wall, "ceiling lamp" hangs from the ceiling), and each kind
// has a builder that returns the object as a few primitives in its own frame, plus the flat
// tops that other objects may stand on. The scene (scene.cpp) decides where objects go.
#include <string>
#include <vector>

#include "synth/primitives.h"
#include "synth/random.h"

namespace hierslam::synth {

enum class ObjectKind {
  WallMounted,    ///< pictures, switches, doors, windows, curtains, wall cabinets ...
  Ceiling,        ///< lamps, beams, pipes, fans hanging from the ceiling
  TallFurniture,  ///< wardrobes, shelves, fridges, floor lamps: always against a wall
  LowFurniture,   ///< tables, beds, sofas, chairs: anywhere on the floor
  FlatOnFloor,    ///< rugs and mats
  Small,          ///< everything else, on the floor, on furniture or on shelves
};

ObjectKind classify_class_name(const std::string& name);

/// A flat horizontal area objects may be put on: [x0, x1] x [y0, y1] at height z, with room
/// for objects up to max_height tall.
struct SupportArea {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0, z = 0, max_height = 0;
  double area() const { return (x1 - x0) * (y1 - y0); }
};

/// An object in its own frame.
///  - Floor objects (furniture, rugs, small objects): footprint centred on the origin, standing
///    on z = 0, the back (the side that goes against a wall) towards +y.
///  - Wall objects: the wall is the plane y = 0, the object in y >= 0, x along the wall,
///    z the height above the floor.
///  - Ceiling objects: the ceiling is the plane z = 0, the object in z <= 0.
struct ObjectModel {
  std::vector<Primitive> parts;
  std::vector<SupportArea> supports;
  bool prefers_wall = false;  ///< floor objects that usually stand against a wall
};

/// Two materials for an object: the main one and one for a contrasting part (mattress, window
/// pane, lamp shade).
struct ObjectMaterials {
  Material main, second;
};

/// Furniture (tall or low) or a rug, by name.
ObjectModel floor_object_model(const std::string& name, ObjectKind kind, double room_height,
                               SeededRandom& rng, const ObjectMaterials& materials);
/// A wall-mounted object, by name; `wall_height` bounds where it may sit.
ObjectModel wall_object_model(const std::string& name, double wall_height, SeededRandom& rng,
                              const ObjectMaterials& materials);
/// A ceiling object, by name; the whole object stays within `max_drop` of the ceiling.
ObjectModel ceiling_object_model(const std::string& name, double max_drop, double room_span,
                                 SeededRandom& rng, const ObjectMaterials& materials);
/// A small object about `size` metres across (shapes chosen by name where it tells, e.g. ball,
/// bottle, book, else at random).
ObjectModel small_object_model(const std::string& name, double size, SeededRandom& rng,
                               const ObjectMaterials& materials);
/// A thin plaque for a small object that found no room anywhere else (hung on a wall).
ObjectModel wall_plaque_model(double size, SeededRandom& rng, const ObjectMaterials& materials);

/// Uniform scaling about the origin (used to fit many pieces of furniture into one room).
void scale_model(ObjectModel& model, double factor);
/// Bounding box of the parts in the model's frame.
Aabb model_bounds(const ObjectModel& model);

}  // namespace hierslam::synth
