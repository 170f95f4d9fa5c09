// Rendering: Intrinsics, SE(3) helpers, render() / render_backward() on arrays, image metrics
// and PNG writers.
#include <hierslam/error.h>
#include <hierslam/evaluation.h>
#include <hierslam/rasterizer.h>
#include <hierslam/se3.h>
#include <hierslam/visualization.h>

#include "common.h"

namespace hierslam::pyb {

Intrinsics intrinsics_from(const py::handle& obj, const py::handle& width, const py::handle& height) {
  Intrinsics k;
  if (py::isinstance<Intrinsics>(obj)) {
    k = obj.cast<Intrinsics>();
  } else {
    if (obj.is_none()) throw py::value_error("intrinsics: required, as (fx, fy, cx, cy) or an Intrinsics");
    std::vector<double> v;
    try {
      v = obj.cast<std::vector<double>>();
    } catch (const py::cast_error&) {
      throw py::type_error("intrinsics: expected (fx, fy, cx, cy) or an Intrinsics");
    }
    if (v.size() != 4)
      throw py::value_error("intrinsics: expected 4 values (fx, fy, cx, cy), got " + std::to_string(v.size()));
    k.fx = v[0], k.fy = v[1], k.cx = v[2], k.cy = v[3];
    if (width.is_none()) throw py::value_error("width: required (the image width in pixels)");
    if (height.is_none()) throw py::value_error("height: required (the image height in pixels)");
  }
  auto as_int = [](const py::handle& h, const char* name) {
    try {
      return h.cast<int>();
    } catch (const py::cast_error&) {
      throw py::type_error(std::string(name) + ": expected an int");
    }
  };
  if (!width.is_none()) k.width = as_int(width, "width");
  if (!height.is_none()) k.height = as_int(height, "height");
  if (k.width <= 0) throw py::value_error("width: must be positive, got " + std::to_string(k.width));
  if (k.height <= 0) throw py::value_error("height: must be positive, got " + std::to_string(k.height));
  if (!k.valid()) throw py::value_error("intrinsics: focal lengths must be positive and the centre finite");
  return k;
}

std::unique_ptr<Rasterizer> make_backend(const std::string& name) {
  if (name != "cpu" && name != "vulkan" && name != "auto" && name.rfind("vulkan:", 0) != 0)
    throw py::value_error("backend: unknown backend '" + name + "' (available: cpu, vulkan, vulkan:<device>, auto)");
  return make_rasterizer(name);  // no Vulkan device etc.: hierslam.Error saying why
}

GaussianMap map_from_arrays(const char* fn, const py::handle& means, const py::handle& log_radii,
                            const py::handle& colors, const py::handle& opacity_logits,
                            const py::handle& semantics) {
  const std::string f = fn;
  FloatArray m = float_array(means, f + ": means", {-1, 3}, "(N, 3)");
  const py::ssize_t n = m.shape(0);
  const std::string ns = "(" + std::to_string(n) + ",)";
  const std::string n3 = "(" + std::to_string(n) + ", 3)";
  FloatArray r = float_array(log_radii, f + ": log_radii", {n}, ns);
  FloatArray c = float_array(colors, f + ": colors", {n, 3}, n3);
  FloatArray o = float_array(opacity_logits, f + ": opacity_logits", {n}, ns);
  std::optional<FloatArray> s;
  int d = 0;
  if (!semantics.is_none()) {
    s = float_array(semantics, f + ": semantics", {n, -1}, "(" + std::to_string(n) + ", D) or None");
    d = static_cast<int>(s->shape(1));
  }
  GaussianMap map(d);
  map.resize(static_cast<size_t>(n));
  std::memcpy(map.means(), m.data(), sizeof(float) * 3 * n);
  std::memcpy(map.log_radii(), r.data(), sizeof(float) * n);
  std::memcpy(map.colors(), c.data(), sizeof(float) * 3 * n);
  std::memcpy(map.opacity_logits(), o.data(), sizeof(float) * n);
  if (d > 0) std::memcpy(map.semantics(), s->data(), sizeof(float) * d * n);
  return map;
}

namespace {

struct Rendered {
  RenderResult result;
  RasterSettings settings;
  Camera camera;
};

Rendered forward(const GaussianMap& map, const Intrinsics& k, const Mat4& T, Rasterizer& raster) {
  Rendered r;
  r.camera.intrinsics = k;
  r.camera.world_to_camera = T;
  r.settings.render_semantics = map.semantic_dims() > 0;
  py::gil_scoped_release release;
  r.result = raster.forward(map, r.camera, r.settings);
  return r;
}

py::dict outputs(RenderResult&& r, int d) {
  py::dict out;
  out["color"] = image_to_numpy(std::move(r.color), true);
  out["depth"] = image_to_numpy(std::move(r.depth), true);
  out["silhouette"] = image_to_numpy(std::move(r.silhouette), true);
  if (d > 0) out["semantics"] = image_to_numpy(std::move(r.semantics), false);
  return out;
}

ImageF grad_image(const py::handle& g, const char* name, int channels, const Intrinsics& k) {
  if (g.is_none()) return {};
  return image_from(g, std::string("render_backward: ") + name, channels, k.width, k.height);
}

}  // namespace

py::dict render_map(const GaussianMap& map, const Intrinsics& k, const Mat4& T, const std::string& backend) {
  auto raster = make_backend(backend);
  Rendered r = forward(map, k, T, *raster);
  return outputs(std::move(r.result), map.semantic_dims());
}

py::dict render_map_backward(const GaussianMap& map, const Intrinsics& k, const Mat4& T,
                             const std::string& backend, const py::handle& grad_color,
                             const py::handle& grad_depth, const py::handle& grad_silhouette,
                             const py::handle& grad_semantics) {
  const int d = map.semantic_dims();
  RenderGradInput g;
  g.color = grad_image(grad_color, "grad_color", 3, k);
  g.depth = grad_image(grad_depth, "grad_depth", 1, k);
  g.silhouette = grad_image(grad_silhouette, "grad_silhouette", 1, k);
  if (!grad_semantics.is_none()) {
    if (d == 0) throw py::value_error("render_backward: grad_semantics: given, but semantics is None (D = 0)");
    g.semantics = grad_image(grad_semantics, "grad_semantics", d, k);
  }
  auto raster = make_backend(backend);
  Rendered r = forward(map, k, T, *raster);
  MapGradients grads;
  {
    py::gil_scoped_release release;
    grads = raster->backward(map, r.camera, r.settings, r.result, g);
  }
  const py::ssize_t n = static_cast<py::ssize_t>(map.size());
  py::dict out;
  out["means"] = vector_to_numpy(std::move(grads.means), {n, 3});
  out["log_radii"] = vector_to_numpy(std::move(grads.log_radii), {n});
  out["colors"] = vector_to_numpy(std::move(grads.colors), {n, 3});
  out["opacity_logits"] = vector_to_numpy(std::move(grads.opacity_logits), {n});
  if (d > 0) {
    if (grads.semantics.empty()) grads.semantics.assign(size_t(n) * size_t(d), 0.f);  // not rendered: zero
    out["semantics"] = vector_to_numpy(std::move(grads.semantics), {n, py::ssize_t(d)});
  }
  py::array_t<double> pose(6);
  for (int i = 0; i < 6; ++i) pose.mutable_at(i) = grads.pose[i];
  out["pose"] = pose;
  return out;
}

namespace {

const char* kRenderDoc = R"doc(Render Gaussians given as arrays from one camera.

Arguments (float32 or float64; converted to float32 once, no copy for C-ordered float32):
    means: (N, 3) world-frame centres, metres.
    log_radii: (N,) natural log of the radii (isotropic Gaussians), metres.
    colors: (N, 3) RGB in [0, 1].
    opacity_logits: (N,) opacity = sigmoid(logit).
    semantics: (N, D) semantic embeddings, or None (D = 0).
    intrinsics: (fx, fy, cx, cy) in pixels (OpenCV centres), or an Intrinsics (whose size is
        used when width/height are not given).
    width, height: the image size in pixels.
    world_to_camera: (4, 4) rigid transform T_cw (camera x right, y down, z forward).
    backend: rasterizer backend: "cpu" (OpenMP), "vulkan" (or "vulkan:<device>") or "auto".

Returns a dict of float32 arrays: "color" (H, W, 3), "depth" (H, W) (blended camera-space z,
not divided by the silhouette), "silhouette" (H, W) (sum of alpha T), and "semantics"
(H, W, D) when D > 0.

Raises ValueError (wrong shape, naming the argument), TypeError (wrong dtype, naming it).)doc";

const char* kBackwardDoc = R"doc(Gradients of a loss through render() with the same inputs.

The grad_* arguments are dL/d(output) with the shapes render() returns ((H, W, 3), (H, W),
(H, W), (H, W, D)); a missing one is zero. Runs the forward pass, then the hand-written
backward pass.

Returns a dict of arrays shaped like the inputs: "means" (N, 3), "log_radii" (N,), "colors"
(N, 3), "opacity_logits" (N,), "semantics" (N, D) when D > 0 (float32), and "pose" (6,)
(float64): dL/dxi at xi = 0 for the left update T_cw <- exp(xi^) T_cw, translation first.)doc";

}  // namespace

void init_render(py::module_& m) {
  py::class_<Intrinsics>(m, "Intrinsics",
      "Pinhole intrinsics in pixels (OpenCV convention: pixel (u, v) is centred at (u, v)) and "
      "the image size.")
      .def(py::init([](double fx, double fy, double cx, double cy, int width, int height) {
             Intrinsics k;
             k.fx = fx, k.fy = fy, k.cx = cx, k.cy = cy, k.width = width, k.height = height;
             return k;
           }),
           py::arg("fx"), py::arg("fy"), py::arg("cx"), py::arg("cy"), py::arg("width"), py::arg("height"),
           "Intrinsics(fx, fy, cx, cy, width, height).")
      .def_readwrite("fx", &Intrinsics::fx, "Focal length along x, pixels.")
      .def_readwrite("fy", &Intrinsics::fy, "Focal length along y, pixels.")
      .def_readwrite("cx", &Intrinsics::cx, "Principal point x, pixels.")
      .def_readwrite("cy", &Intrinsics::cy, "Principal point y, pixels.")
      .def_readwrite("width", &Intrinsics::width, "Image width, pixels.")
      .def_readwrite("height", &Intrinsics::height, "Image height, pixels.")
      .def("scaled", &Intrinsics::scaled, py::arg("factor"),
           "The intrinsics of the image resized by `factor` (0.5 halves each side).")
      .def("cropped", &Intrinsics::cropped, py::arg("left"), py::arg("top"), py::arg("new_width"),
           py::arg("new_height"), "The intrinsics of the sub-image whose top-left pixel is (left, top).")
      .def("valid", &Intrinsics::valid, "Positive focal lengths and size, finite centre.")
      .def_property_readonly("K", [](const Intrinsics& k) {
             Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
             K(0, 0) = k.fx, K(1, 1) = k.fy, K(0, 2) = k.cx, K(1, 2) = k.cy;
             return K;
           }, "The 3x3 camera matrix (float64).")
      .def("__repr__", [](const Intrinsics& k) {
        return "Intrinsics(fx=" + std::to_string(k.fx) + ", fy=" + std::to_string(k.fy) +
               ", cx=" + std::to_string(k.cx) + ", cy=" + std::to_string(k.cy) +
               ", width=" + std::to_string(k.width) + ", height=" + std::to_string(k.height) + ")";
      });

  // SE(3): twists (6,) translation first, poses (4, 4) float64.
  m.def("se3_exp", &se3_exp, py::arg("xi"),
        "exp of the twist xi = (rho, phi) (translation first): a (4, 4) rigid transform.");
  m.def("se3_log", &se3_log, py::arg("T"), "The twist (6,) of a rigid transform (inverse of se3_exp).");
  m.def("se3_inverse", &se3_inverse, py::arg("T"), "Inverse of a rigid transform.");
  m.def("se3_left_update", &se3_left_update, py::arg("xi"), py::arg("T"),
        "exp(xi^) T: the left update of a world-to-camera pose (the convention of pose gradients).");

  m.def("render",
        [](const py::handle& means, const py::handle& log_radii, const py::handle& colors,
           const py::handle& opacity_logits, const py::handle& semantics, const py::handle& intrinsics,
           const py::handle& width, const py::handle& height, const py::handle& world_to_camera,
           const std::string& backend) {
          const Intrinsics k = intrinsics_from(intrinsics, width, height);
          const Mat4 T = pose_from(world_to_camera, "render: world_to_camera");
          GaussianMap map = map_from_arrays("render", means, log_radii, colors, opacity_logits, semantics);
          return render_map(map, k, T, backend);
        },
        py::arg("means"), py::arg("log_radii"), py::arg("colors"), py::arg("opacity_logits"),
        py::arg("semantics") = py::none(), py::kw_only(), py::arg("intrinsics"),
        py::arg("width") = py::none(), py::arg("height") = py::none(), py::arg("world_to_camera"),
        py::arg("backend") = "cpu", kRenderDoc);

  m.def("render_backward",
        [](const py::handle& means, const py::handle& log_radii, const py::handle& colors,
           const py::handle& opacity_logits, const py::handle& semantics, const py::handle& intrinsics,
           const py::handle& width, const py::handle& height, const py::handle& world_to_camera,
           const std::string& backend, const py::handle& grad_color, const py::handle& grad_depth,
           const py::handle& grad_silhouette, const py::handle& grad_semantics) {
          const Intrinsics k = intrinsics_from(intrinsics, width, height);
          const Mat4 T = pose_from(world_to_camera, "render_backward: world_to_camera");
          GaussianMap map =
              map_from_arrays("render_backward", means, log_radii, colors, opacity_logits, semantics);
          return render_map_backward(map, k, T, backend, grad_color, grad_depth, grad_silhouette,
                                     grad_semantics);
        },
        py::arg("means"), py::arg("log_radii"), py::arg("colors"), py::arg("opacity_logits"),
        py::arg("semantics") = py::none(), py::kw_only(), py::arg("intrinsics"),
        py::arg("width") = py::none(), py::arg("height") = py::none(), py::arg("world_to_camera"),
        py::arg("backend") = "cpu", py::arg("grad_color") = py::none(), py::arg("grad_depth") = py::none(),
        py::arg("grad_silhouette") = py::none(), py::arg("grad_semantics") = py::none(), kBackwardDoc);

  // Image metrics (evaluation.h) on numpy images: (H, W, C) or (H, W) floats.
  m.def("psnr",
        [](const py::handle& a, const py::handle& b) {
          ImageF x = image_from(a, "psnr: a", 0), y = image_from(b, "psnr: b", 0);
          return psnr(x, y);
        },
        py::arg("a"), py::arg("b"), "PSNR in dB with peak 1 (+inf for identical images).");
  m.def("ssim",
        [](const py::handle& a, const py::handle& b) {
          ImageF x = image_from(a, "ssim: a", 0), y = image_from(b, "ssim: b", 0);
          return ssim(x, y);
        },
        py::arg("a"), py::arg("b"), "Mean SSIM (11x11 Gaussian window, sigma 1.5).");
  m.def("depth_l1",
        [](const py::handle& rendered, const py::handle& observed) {
          ImageF x = image_from(rendered, "depth_l1: rendered", 1), y = image_from(observed, "depth_l1: observed", 1);
          return depth_l1(x, y);
        },
        py::arg("rendered"), py::arg("observed"),
        "Mean |rendered - observed| in metres over pixels where both depths are valid.");

  // PNG writers (visualization.h).
  m.def("save_color_png",
        [](const std::string& path, const py::handle& rgb) { save_color_png(path, image_from(rgb, "save_color_png: rgb", 3)); },
        py::arg("path"), py::arg("rgb"), "Writes an (H, W, 3) RGB image in [0, 1] as an 8-bit PNG.");
  m.def("save_depth_png",
        [](const std::string& path, const py::handle& depth, float max_depth) {
          save_depth_png(path, image_from(depth, "save_depth_png: depth", 1), max_depth);
        },
        py::arg("path"), py::arg("depth"), py::arg("max_depth"),
        "Writes an (H, W) depth image (metres) through the turbo colour map over [0, max_depth].");
  m.def("save_panel_png",
        [](const std::string& path, const std::vector<py::object>& images, const std::vector<std::string>& labels) {
          std::vector<ImageF> imgs;
          for (size_t i = 0; i < images.size(); ++i)
            imgs.push_back(image_from(images[i], "save_panel_png: images[" + std::to_string(i) + "]", 3));
          save_panel_png(path, imgs, labels);
        },
        py::arg("path"), py::arg("images"), py::arg("labels") = std::vector<std::string>{},
        "Writes (H, W, 3) images of one height side by side as a PNG, optionally labelled.");
}

}  // namespace hierslam::pyb
