// hierslam._core: the module, its exception, and the registration of each binding file.
#include <hierslam/error.h>

#include "common.h"

namespace py = pybind11;

PYBIND11_MODULE(_core, m) {
  m.doc() =
      "hierslam's C++ engine from Python: the rasterizer and its gradients, Gaussian maps, "
      "dataset readers, the synthetic scene, and whole SLAM runs. Import it as `hierslam`.";

  // hierslam::Error (every failure of the library, its message naming the file or argument
  // at fault) becomes hierslam.Error, a RuntimeError.
  static py::exception<hierslam::Error> error(m, "Error", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const hierslam::Error& e) {
      error(e.what());
    }
  });
  error.attr("__doc__") =
      "An error of the hierslam library (a RuntimeError): a missing or corrupt file, a bad "
      "config key, an invalid argument. The message is the C++ one and names the file or the "
      "argument at fault.";

  hierslam::pyb::init_render(m);
  hierslam::pyb::init_maps(m);
  hierslam::pyb::init_datasets(m);
  hierslam::pyb::init_slam(m);
}
