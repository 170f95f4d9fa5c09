// Maps: GaussianMap with its buffers as numpy views, PLY files, seeding from depth.
#include <hierslam/error.h>
#include <hierslam/map_init.h>
#include <hierslam/map_io.h>

#include "common.h"

namespace hierslam::pyb {

void PyGaussianMap::check_growth(size_t new_size, const char* who) const {
  if (live_views == 0 || new_size <= map.capacity()) return;
  throw Error(std::string("GaussianMap.") + who + ": " + std::to_string(live_views) +
              " numpy view(s) of this map's buffers are alive and the buffers would have to grow "
              "(size " + std::to_string(new_size) + " > capacity " + std::to_string(map.capacity()) +
              "), which would leave them dangling; call reserve() before taking views, copy the "
              "arrays (np.array(m.means)), or delete the views first");
}

namespace {

// The base object of every view: holds a reference to the Python map (keeping it alive) and
// counts itself in the map's live views.
struct ViewOwner {
  PyObject* map_object;
  PyGaussianMap* holder;
};

py::capsule view_owner(const py::object& self) {
  auto& holder = self.cast<PyGaussianMap&>();
  auto* owner = new ViewOwner{self.inc_ref().ptr(), &holder};
  ++holder.live_views;
  return py::capsule(owner, [](void* p) {
    auto* o = static_cast<ViewOwner*>(p);
    --o->holder->live_views;
    Py_DECREF(o->map_object);
    delete o;
  });
}

/// A writable (n, cols) or (n,) view of `data`, or an empty array when there is nothing to view.
py::array_t<float> buffer_view(const py::object& self, float* data, size_t n, int cols, bool vector) {
  std::vector<py::ssize_t> shape = vector ? std::vector<py::ssize_t>{py::ssize_t(n)}
                                          : std::vector<py::ssize_t>{py::ssize_t(n), py::ssize_t(cols)};
  if (n == 0 || cols == 0 || data == nullptr) return py::array_t<float>(shape);
  return py::array_t<float>(shape, data, view_owner(self));
}

void copy_into(float* dst, const py::handle& value, const std::string& name, size_t n, int cols, bool vector) {
  std::vector<py::ssize_t> shape = vector ? std::vector<py::ssize_t>{py::ssize_t(n)}
                                          : std::vector<py::ssize_t>{py::ssize_t(n), py::ssize_t(cols)};
  const std::string text = vector ? "(" + std::to_string(n) + ",)"
                                  : "(" + std::to_string(n) + ", " + std::to_string(cols) + ")";
  FloatArray a = float_array(value, name, shape, text);
  if (a.size() > 0) std::memcpy(dst, a.data(), sizeof(float) * a.size());
}

const char* kMapDoc = R"doc(A map of isotropic 3D Gaussians (structure of arrays).

Per Gaussian: mean (3, world frame, metres), log radius (natural log of metres), colour
(3, [0, 1]), opacity logit (opacity = sigmoid(logit)) and a semantic embedding of width
semantic_dims (D, fixed when the map is made).

The properties means (N, 3), log_radii (N,), colors (N, 3), opacity_logits (N,) and
semantics (N, D) are writable float32 numpy views of the map's own buffers: no copy. A view
keeps the map alive (its numpy base holds a reference to the map), so it stays valid after
`del map`. Growing the map (add, append, resize, reserve, add_from_depth) past its capacity
would move the buffers: while any view is alive such a call raises hierslam.Error instead;
call reserve(n) first, or take copies (np.array(m.means)). Shrinking (clear, resize to fewer,
remove_if) keeps the buffers in place; a view then still shows N rows, of which those past the
new size are stale. Assigning to a property (m.colors = array) copies into the buffer.)doc";

}  // namespace

void init_maps(py::module_& m) {
  py::class_<PyGaussianMap>(m, "GaussianMap", kMapDoc)
      .def(py::init<int>(), py::arg("semantic_dims") = 0,
           "An empty map whose Gaussians carry `semantic_dims` semantic values (0: none).")
      .def("__len__", [](const PyGaussianMap& h) { return h.map.size(); })
      .def("size", [](const PyGaussianMap& h) { return h.map.size(); }, "Number of Gaussians.")
      .def_property_readonly("semantic_dims", [](const PyGaussianMap& h) { return h.map.semantic_dims(); },
                             "D, the width of the semantic embedding.")
      .def_property_readonly("capacity", [](const PyGaussianMap& h) { return h.map.capacity(); },
                             "Gaussians the buffers hold before they must grow (and move).")
      .def_property_readonly("live_views", [](const PyGaussianMap& h) { return h.live_views; },
                             "Number of numpy views of the buffers alive now.")
      .def("reserve",
           [](PyGaussianMap& h, size_t n) {
             h.check_growth(n, "reserve");
             h.map.reserve(n);
           },
           py::arg("n"), "Make room for n Gaussians, so that growing up to n does not move the buffers.")
      .def("clear", [](PyGaussianMap& h) { h.map.clear(); }, "Remove every Gaussian (the buffers stay).")
      .def("resize",
           [](PyGaussianMap& h, size_t n) {
             h.check_growth(n, "resize");
             h.map.resize(n);
           },
           py::arg("n"), "Grow (new entries zero) or shrink to n Gaussians.")
      .def("add",
           [](PyGaussianMap& h, const py::handle& means, const py::handle& log_radii, const py::handle& colors,
              const py::handle& opacity_logits, const py::handle& semantics) {
             py::module_ np = py::module_::import("numpy");
             // Integers are taken as numbers here (add([0, 0, 2], ...)); other non-floats are refused.
             auto num = [&](const py::handle& x) {
               py::array a = np.attr("asarray")(x);
               const char k = dtype_kind(a.dtype());
               return (k == 'i' || k == 'u' || k == 'b') ? py::array(a.attr("astype")("float64")) : a;
             };
             auto two = [&](const py::handle& x) { return x.is_none() ? py::object(py::none()) : np.attr("atleast_2d")(num(x)); };
             auto one = [&](const py::handle& x) { return np.attr("atleast_1d")(num(x)); };
             py::object sem = py::reinterpret_borrow<py::object>(semantics);
             if (semantics.is_none() && h.map.semantic_dims() > 0) {
               // zeros of the right width for every Gaussian added
               const py::ssize_t n = py::array(np.attr("atleast_2d")(means)).shape(0);
               sem = np.attr("zeros")(py::make_tuple(n, h.map.semantic_dims()), "float32");
             }
             GaussianMap add = map_from_arrays("GaussianMap.add", two(means), one(log_radii), two(colors),
                                               one(opacity_logits), two(sem));
             if (add.semantic_dims() != h.map.semantic_dims())
               throw py::value_error("GaussianMap.add: semantics: expected " +
                                     std::to_string(h.map.semantic_dims()) + " values per Gaussian, got " +
                                     std::to_string(add.semantic_dims()));
             h.check_growth(h.map.size() + add.size(), "add");
             h.map.append(add);
             return add.size();
           },
           py::arg("means"), py::arg("log_radii"), py::arg("colors"), py::arg("opacity_logits"),
           py::arg("semantics") = py::none(),
           "Append Gaussians: one (mean (3,), scalars, colour (3,)) or N of them ((N, 3), (N,), ...). "
           "semantics (N, D) or None (zeros). Returns the number added.")
      .def("append",
           [](PyGaussianMap& h, const PyGaussianMap& other) {
             if (other.map.semantic_dims() != h.map.semantic_dims())
               throw py::value_error("GaussianMap.append: other: semantic_dims " +
                                     std::to_string(other.map.semantic_dims()) + " != " +
                                     std::to_string(h.map.semantic_dims()));
             h.check_growth(h.map.size() + other.map.size(), "append");
             h.map.append(other.map);
           },
           py::arg("other"), "Append every Gaussian of `other` (same semantic_dims).")
      .def("remove_if",
           [](PyGaussianMap& h, const py::handle& remove) {
             py::array a = as_array(remove, "GaussianMap.remove_if: remove");
             if (a.ndim() != 1 || static_cast<size_t>(a.shape(0)) != h.map.size())
               throw py::value_error("GaussianMap.remove_if: remove: expected shape (" +
                                     std::to_string(h.map.size()) + ",), got " + shape_str(a));
             auto b = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>::ensure(
                 py::module_::import("numpy").attr("asarray")(a).attr("astype")("bool"));
             std::vector<unsigned char> flags(b.data(), b.data() + b.size());
             return h.map.remove_if(flags);
           },
           py::arg("remove"),
           "Remove the Gaussians whose flag (bool array (N,)) is true, keeping the order of the others. "
           "Returns the number removed.")
      .def("copy", [](const PyGaussianMap& h) { return PyGaussianMap(GaussianMap(h.map)); },
           "An independent copy of the map.")
      .def_property_readonly("parameter_bytes", [](const PyGaussianMap& h) { return h.map.parameter_bytes(); },
                             "Bytes of parameter storage in use.")
      .def_property_readonly("semantic_bytes", [](const PyGaussianMap& h) { return h.map.semantic_bytes(); },
                             "Bytes of the semantic embeddings alone.")
      .def_property("means",
           [](py::object self) { auto& h = self.cast<PyGaussianMap&>(); return buffer_view(self, h.map.means(), h.map.size(), 3, false); },
           [](PyGaussianMap& h, const py::handle& v) { copy_into(h.map.means(), v, "GaussianMap.means", h.map.size(), 3, false); },
           "(N, 3) float32 view: world-frame centres, metres.")
      .def_property("log_radii",
           [](py::object self) { auto& h = self.cast<PyGaussianMap&>(); return buffer_view(self, h.map.log_radii(), h.map.size(), 1, true); },
           [](PyGaussianMap& h, const py::handle& v) { copy_into(h.map.log_radii(), v, "GaussianMap.log_radii", h.map.size(), 1, true); },
           "(N,) float32 view: natural log of the radii, metres.")
      .def_property("colors",
           [](py::object self) { auto& h = self.cast<PyGaussianMap&>(); return buffer_view(self, h.map.colors(), h.map.size(), 3, false); },
           [](PyGaussianMap& h, const py::handle& v) { copy_into(h.map.colors(), v, "GaussianMap.colors", h.map.size(), 3, false); },
           "(N, 3) float32 view: RGB in [0, 1].")
      .def_property("opacity_logits",
           [](py::object self) { auto& h = self.cast<PyGaussianMap&>(); return buffer_view(self, h.map.opacity_logits(), h.map.size(), 1, true); },
           [](PyGaussianMap& h, const py::handle& v) { copy_into(h.map.opacity_logits(), v, "GaussianMap.opacity_logits", h.map.size(), 1, true); },
           "(N,) float32 view: opacity logits (opacity = sigmoid(logit)).")
      .def_property("semantics",
           [](py::object self) { auto& h = self.cast<PyGaussianMap&>(); return buffer_view(self, h.map.semantics(), h.map.size(), h.map.semantic_dims(), false); },
           [](PyGaussianMap& h, const py::handle& v) { copy_into(h.map.semantics(), v, "GaussianMap.semantics", h.map.size(), h.map.semantic_dims(), false); },
           "(N, D) float32 view: semantic embeddings ((N, 0) when D = 0).")
      .def("render",
           [](const PyGaussianMap& h, const py::handle& intrinsics, const py::handle& width,
              const py::handle& height, const py::handle& world_to_camera, const std::string& backend) {
             const Intrinsics k = intrinsics_from(intrinsics, width, height);
             return render_map(h.map, k, pose_from(world_to_camera, "GaussianMap.render: world_to_camera"), backend);
           },
           py::kw_only(), py::arg("intrinsics"), py::arg("width") = py::none(), py::arg("height") = py::none(),
           py::arg("world_to_camera"), py::arg("backend") = "cpu",
           "hierslam.render() of this map (no copy of its buffers): a dict color, depth, silhouette[, semantics].")
      .def("render_backward",
           [](const PyGaussianMap& h, const py::handle& intrinsics, const py::handle& width,
              const py::handle& height, const py::handle& world_to_camera, const std::string& backend,
              const py::handle& gc, const py::handle& gd, const py::handle& gs, const py::handle& gsem) {
             const Intrinsics k = intrinsics_from(intrinsics, width, height);
             return render_map_backward(h.map, k, pose_from(world_to_camera, "GaussianMap.render_backward: world_to_camera"),
                                        backend, gc, gd, gs, gsem);
           },
           py::kw_only(), py::arg("intrinsics"), py::arg("width") = py::none(), py::arg("height") = py::none(),
           py::arg("world_to_camera"), py::arg("backend") = "cpu", py::arg("grad_color") = py::none(),
           py::arg("grad_depth") = py::none(), py::arg("grad_silhouette") = py::none(),
           py::arg("grad_semantics") = py::none(),
           "hierslam.render_backward() of this map: gradients per parameter and the pose (6,).")
      .def("add_from_depth",
           [](PyGaussianMap& h, const py::handle& color, const py::handle& depth, const Intrinsics& k,
              const py::handle& camera_to_world, const py::handle& mask, uint64_t seed) {
             const std::string f = "GaussianMap.add_from_depth: ";
             ImageF c = image_from(color, f + "color", 3);
             ImageF d = image_from(depth, f + "depth", 1, c.width, c.height);
             const Mat4 T = pose_from(camera_to_world, f + "camera_to_world");
             std::optional<ImageU8> mk;
             if (!mask.is_none()) {
               py::array a = as_array(mask, f + "mask");
               if (a.ndim() != 2 || a.shape(0) != c.height || a.shape(1) != c.width)
                 throw py::value_error(f + "mask: expected shape (" + std::to_string(c.height) + ", " +
                                       std::to_string(c.width) + "), got " + shape_str(a));
               auto b = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>::ensure(
                   py::module_::import("numpy").attr("asarray")(a).attr("astype")("bool"));
               mk.emplace(c.width, c.height, 1);
               std::memcpy(mk->data.data(), b.data(), mk->data.size());
             }
             size_t candidates = 0;
             for (size_t i = 0; i < d.data.size(); ++i)
               if (d.data[i] > 0 && (!mk || mk->data[i])) ++candidates;
             h.check_growth(h.map.size() + candidates, "add_from_depth");
             py::gil_scoped_release release;
             return add_gaussians_from_depth(h.map, c, d, k, T, mk ? &*mk : nullptr, seed);
           },
           py::arg("color"), py::arg("depth"), py::arg("intrinsics"), py::arg("camera_to_world"),
           py::arg("mask") = py::none(), py::arg("seed") = 0,
           "Append one Gaussian per pixel with depth > 0 (and mask true, when given): at the "
           "back-projected point, the pixel's colour, opacity logit 0, radius depth / mean focal "
           "length, semantics uniform in [0, 1). color (H, W, 3), depth (H, W) metres, "
           "camera_to_world (4, 4). Returns the number added.")
      .def("save_ply", [](const PyGaussianMap& h, const std::string& path) { save_map_ply(path, h.map); },
           py::arg("path"), "Write the map as a 3DGS-compatible binary PLY (docs/formats.md).")
      .def_static("load_ply", [](const std::string& path) { return PyGaussianMap(load_map_ply(path)); },
                  py::arg("path"), "Read a map written by save_ply (or any 3DGS PLY with isotropic scales).")
      .def("__repr__", [](const PyGaussianMap& h) {
        return "GaussianMap(size=" + std::to_string(h.map.size()) + ", semantic_dims=" +
               std::to_string(h.map.semantic_dims()) + ")";
      });

  m.def("load_map_ply", [](const std::string& path) { return PyGaussianMap(load_map_ply(path)); },
        py::arg("path"), "Read a map PLY (GaussianMap.load_ply).");
  m.def("save_map_ply", [](const std::string& path, const PyGaussianMap& h) { save_map_ply(path, h.map); },
        py::arg("path"), py::arg("map"), "Write a map PLY (GaussianMap.save_ply).");
}

}  // namespace hierslam::pyb
