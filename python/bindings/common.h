#pragma once
// Shared by the binding files: numpy <-> hierslam conversions and argument checks.
//
// Conventions of the Python side (docs/formats.md "Python arrays"):
//  - float arrays may be float32 or float64; they are converted to float32 (C order) once,
//    and a float32 C-ordered array is not copied by the conversion;
//  - a wrong shape raises ValueError, a wrong dtype TypeError, both naming the argument;
//  - images are numpy (H, W, C) (channels last, C order), one-channel images (H, W);
//  - poses are (4, 4) float64.
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <hierslam/camera.h>
#include <hierslam/rasterizer.h>
#include <hierslam/gaussian_map.h>
#include <hierslam/image.h>
#include <hierslam/se3.h>

namespace hierslam::pyb {

namespace py = pybind11;
using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

/// "(4, 2)" for an array of that shape.
inline std::string shape_str(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    if (i) s += ", ";
    s += std::to_string(a.shape(i));
  }
  if (a.ndim() == 1) s += ",";
  return s + ")";
}

/// `obj` as a numpy array (no copy for an ndarray), or TypeError naming `name`.
inline py::array as_array(const py::handle& obj, const std::string& name) {
  if (obj.is_none()) throw py::type_error(name + ": expected an array, got None");
  py::array a = py::array::ensure(obj);
  if (!a) {
    PyErr_Clear();
    throw py::type_error(name + ": expected an array, got " +
                         std::string(py::str(py::type::handle_of(obj).attr("__name__"))));
  }
  return a;
}

/// A dtype's kind character and item size, read through its Python attributes: pybind11 2.10
/// (Debian 12's) reads them from numpy's C struct, whose layout numpy 2 changed, and there its
/// item size comes back wrong (a float64 array was refused as "not float64").
inline char dtype_kind(const py::dtype& dt) { return py::str(dt.attr("kind")).cast<std::string>().at(0); }
inline py::ssize_t dtype_itemsize(const py::dtype& dt) { return dt.attr("itemsize").cast<py::ssize_t>(); }

/// Checks that `a` holds float32 or float64 values, else TypeError naming `name`.
inline void check_float_dtype(const py::array& a, const std::string& name) {
  const py::dtype dt = a.dtype();
  const py::ssize_t size = dtype_itemsize(dt);
  if (dtype_kind(dt) != 'f' || (size != 4 && size != 8))
    throw py::type_error(name + ": expected float32 or float64 values, got dtype " +
                         std::string(py::str(py::handle(dt))));
}

/// A float array of the given shape (-1: any extent) as C-ordered float32: the array itself
/// when it already is one, else one converted copy. Raises TypeError / ValueError naming `name`
/// (`shape_text` describes the expected shape in the message, e.g. "(N, 3)").
inline FloatArray float_array(const py::handle& obj, const std::string& name,
                              const std::vector<py::ssize_t>& shape, const std::string& shape_text) {
  py::array a = as_array(obj, name);
  check_float_dtype(a, name);
  bool ok = a.ndim() == static_cast<py::ssize_t>(shape.size());
  for (size_t i = 0; ok && i < shape.size(); ++i)
    if (shape[i] >= 0 && a.shape(i) != shape[i]) ok = false;
  if (!ok)
    throw py::value_error(name + ": expected shape " + shape_text + ", got " + shape_str(a));
  FloatArray f = FloatArray::ensure(a);  // no copy when already float32 and C-ordered
  if (!f) throw py::error_already_set();
  return f;
}

/// A (4, 4) rigid transform from a float array (any float dtype), checked to be rigid.
inline Mat4 pose_from(const py::handle& obj, const std::string& name) {
  py::array a = as_array(obj, name);
  check_float_dtype(a, name);
  if (a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    throw py::value_error(name + ": expected shape (4, 4), got " + shape_str(a));
  auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  Mat4 T;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T(r, c) = d.at(r, c);
  if (!is_valid_rigid(T))
    throw py::value_error(name + ": not a rigid transform (rotation orthonormal to 1e-4, "
                          "last row 0 0 0 1, finite)");
  return T;
}

/// A pose as a (4, 4) float64 array (a copy).
inline py::array_t<double> pose_to_numpy(const Mat4& T) {
  py::array_t<double> out({4, 4});
  auto o = out.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) o(r, c) = T(r, c);
  return out;
}

/// Poses as an (N, 4, 4) float64 array.
inline py::array_t<double> poses_to_numpy(const std::vector<Mat4>& poses) {
  py::array_t<double> out({static_cast<py::ssize_t>(poses.size()), py::ssize_t(4), py::ssize_t(4)});
  auto o = out.mutable_unchecked<3>();
  for (size_t i = 0; i < poses.size(); ++i)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) o(i, r, c) = poses[i](r, c);
  return out;
}

/// Takes ownership of `v` (moved to the heap) and returns a numpy array of `shape` over it: no copy.
template <typename T>
py::array_t<T> vector_to_numpy(std::vector<T>&& v, std::vector<py::ssize_t> shape) {
  auto* heap = new std::vector<T>(std::move(v));
  py::capsule owner(heap, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(shape, heap->data(), owner);
}

/// The shape of an image as numpy sees it: (H, W) for one channel when `squeeze`, else (H, W, C).
template <typename T>
std::vector<py::ssize_t> image_shape(const Image<T>& img, bool squeeze) {
  if (squeeze && img.channels == 1) return {img.height, img.width};
  return {img.height, img.width, img.channels};
}

/// Moves an image into a numpy array (no copy).
template <typename T>
py::array_t<T> image_to_numpy(Image<T>&& img, bool squeeze) {
  auto shape = image_shape(img, squeeze);
  return vector_to_numpy(std::move(img.data), shape);
}

/// A writable numpy view of `img`'s pixels whose base is `owner` (which keeps `img` alive).
/// Valid while `img` is not resized.
template <typename T>
py::array_t<T> image_view(Image<T>& img, py::handle owner, bool squeeze) {
  return py::array_t<T>(image_shape(img, squeeze), img.data.data(), owner);
}

/// An (H, W, channels) or, for channels == 1, (H, W) float image from numpy (float32/float64).
/// channels 0 accepts any (H, W, C) or (H, W). Copies into the image.
inline ImageF image_from(const py::handle& obj, const std::string& name, int channels,
                         int width = -1, int height = -1) {
  py::array a = as_array(obj, name);
  check_float_dtype(a, name);
  const std::string hw = height >= 0 ? "(" + std::to_string(height) + ", " + std::to_string(width)
                                     : std::string("(H, W");
  std::string want;
  if (channels == 1) want = hw + ") or " + hw + ", 1)";
  else if (channels == 0) want = hw + ", C) or " + hw + ")";
  else want = hw + ", " + std::to_string(channels) + ")";
  int c = 0;
  if (a.ndim() == 2) c = 1;
  else if (a.ndim() == 3) c = static_cast<int>(a.shape(2));
  bool ok = (a.ndim() == 2 || a.ndim() == 3) && (channels == 0 || c == channels);
  if (ok && height >= 0) ok = a.shape(0) == height && a.shape(1) == width;
  if (!ok) throw py::value_error(name + ": expected shape " + want + ", got " + shape_str(a));
  FloatArray f = FloatArray::ensure(a);
  ImageF img(static_cast<int>(a.shape(1)), static_cast<int>(a.shape(0)), c);
  std::memcpy(img.data.data(), f.data(), img.data.size() * sizeof(float));
  return img;
}

/// An (H, W) or (H, W, 1) integer image (class ids) as int32.
inline ImageI32 labels_from(const py::handle& obj, const std::string& name, int width = -1,
                            int height = -1) {
  py::array a = as_array(obj, name);
  const char k = dtype_kind(a.dtype());
  if (k != 'i' && k != 'u')
    throw py::type_error(name + ": expected integer class ids, got dtype " + std::string(py::str(py::handle(a.dtype()))));
  bool ok = a.ndim() == 2 || (a.ndim() == 3 && a.shape(2) == 1);
  if (ok && height >= 0) ok = a.shape(0) == height && a.shape(1) == width;
  if (!ok) throw py::value_error(name + ": expected shape (H, W) matching the colour image, got " + shape_str(a));
  auto f = py::array_t<int32_t, py::array::c_style | py::array::forcecast>::ensure(a);
  ImageI32 img(static_cast<int>(a.shape(1)), static_cast<int>(a.shape(0)), 1);
  std::memcpy(img.data.data(), f.data(), img.data.size() * sizeof(int32_t));
  return img;
}

/// Intrinsics from an `Intrinsics` object or a 4-sequence (fx, fy, cx, cy) plus width and height.
/// `width`/`height` may be None when `obj` is an Intrinsics (its size is used).
Intrinsics intrinsics_from(const py::handle& obj, const py::handle& width, const py::handle& height);

/// The rasterizer backend named `name` ("cpu"), else ValueError naming the choices.
std::unique_ptr<Rasterizer> make_backend(const std::string& name);

/// The Python `GaussianMap`: the C++ map plus the count of numpy views of its buffers that are
/// alive, so that an operation that would reallocate the buffers under a live view is refused
/// (hierslam.Error) instead of leaving the view dangling.
struct PyGaussianMap {
  GaussianMap map;
  size_t live_views = 0;
  explicit PyGaussianMap(int semantic_dims = 0) : map(semantic_dims) {}
  explicit PyGaussianMap(GaussianMap&& m) : map(std::move(m)) {}
  /// Throws hierslam::Error when growing to `new_size` would reallocate under live views.
  void check_growth(size_t new_size, const char* who) const;
};

/// A map built from the arrays of render()/render_backward() (checked, converted once).
GaussianMap map_from_arrays(const char* fn, const py::handle& means, const py::handle& log_radii,
                            const py::handle& colors, const py::handle& opacity_logits,
                            const py::handle& semantics);

/// render() / render_backward() of a map (render.cpp).
py::dict render_map(const GaussianMap& map, const Intrinsics& k, const Mat4& T, const std::string& backend);
py::dict render_map_backward(const GaussianMap& map, const Intrinsics& k, const Mat4& T,
                             const std::string& backend, const py::handle& grad_color,
                             const py::handle& grad_depth, const py::handle& grad_silhouette,
                             const py::handle& grad_semantics);

}  // namespace hierslam::pyb

namespace hierslam::pyb {
// Registration functions, one per binding file.
void init_render(py::module_& m);
void init_maps(py::module_& m);
void init_datasets(py::module_& m);
void init_slam(py::module_& m);
}  // namespace hierslam::pyb
