"""Wrong shapes raise ValueError and wrong dtypes TypeError, naming the argument; library
errors raise hierslam.Error (a RuntimeError) with the C++ message."""
import numpy as np
import pytest

import hierslam
from conftest import CAMERA, random_scene


def call(fn=hierslam.render, **over):
    args = dict(random_scene(n=10, d=2, seed=1))
    kw = dict(CAMERA, world_to_camera=np.eye(4))
    for k, v in over.items():
        (args if k in args else kw)[k] = v
    return fn(**args, **kw)


@pytest.mark.parametrize("fn", [hierslam.render, hierslam.render_backward])
@pytest.mark.parametrize("name,bad", [
    ("means", np.zeros((10, 2))),
    ("means", np.zeros(30)),
    ("log_radii", np.zeros(9)),
    ("log_radii", np.zeros((10, 1))),
    ("colors", np.zeros((10, 4))),
    ("opacity_logits", np.zeros(11)),
    ("semantics", np.zeros((9, 2))),
    ("semantics", np.zeros(10)),
    ("world_to_camera", np.eye(3)),
])
def test_wrong_shape_names_the_argument(fn, name, bad):
    with pytest.raises(ValueError, match=name):
        call(fn, **{name: bad})


@pytest.mark.parametrize("name", ["means", "log_radii", "colors", "opacity_logits", "semantics",
                                  "world_to_camera"])
@pytest.mark.parametrize("dtype", [np.int64, np.complex64, np.bool_])
def test_wrong_dtype_names_the_argument(name, dtype):
    good = dict(random_scene(n=10, d=2, seed=1), world_to_camera=np.eye(4))[name]
    with pytest.raises(TypeError, match=name):
        call(**{name: good.astype(dtype)})


def test_not_an_array():
    with pytest.raises(TypeError, match="means"):
        call(means=None)
    with pytest.raises(TypeError, match="colors"):
        call(colors="red")


@pytest.mark.parametrize("name,shape", [("grad_color", (48, 64)), ("grad_color", (47, 64, 3)),
                                        ("grad_depth", (48, 63)), ("grad_silhouette", (48, 64, 2)),
                                        ("grad_semantics", (48, 64, 3))])
def test_wrong_gradient_shape_names_it(name, shape):
    with pytest.raises(ValueError, match=name):
        call(hierslam.render_backward, **{name: np.zeros(shape)})


def test_gradient_dtype_and_missing_semantics():
    with pytest.raises(TypeError, match="grad_depth"):
        call(hierslam.render_backward, grad_depth=np.zeros((48, 64), np.int32))
    with pytest.raises(ValueError, match="grad_semantics"):
        call(hierslam.render_backward, semantics=None, grad_semantics=np.zeros((48, 64, 2)))


def test_camera_arguments():
    with pytest.raises(ValueError, match="intrinsics"):
        call(intrinsics=(1.0, 2.0, 3.0))
    with pytest.raises(ValueError, match="width"):
        call(width=0)
    with pytest.raises(ValueError, match="height"):
        call(height=None)
    with pytest.raises(ValueError, match="world_to_camera.*rigid"):
        call(world_to_camera=np.diag([2.0, 1, 1, 1]))
    with pytest.raises(ValueError, match="backend"):
        call(backend="metal")  # not a backend (cpu, vulkan, vulkan:<device>, auto are)


def test_library_errors_are_hierslam_error(tmp_path):
    assert issubclass(hierslam.Error, RuntimeError)
    with pytest.raises(hierslam.Error, match="nope.ply"):
        hierslam.load_map_ply(str(tmp_path / "nope.ply"))
    with pytest.raises(hierslam.Error, match="missing"):
        hierslam.open_dataset("replica", str(tmp_path), "missing")
    with pytest.raises(hierslam.Error, match="config dict: unknown key 'tracking.iterationz'"):
        hierslam.load_config({"tracking": {"iterationz": 3}})
    assert hierslam.load_config({"tracking": {"iterations": 3}}).source == ""
    with pytest.raises(hierslam.Error, match="text: not valid JSON"):
        hierslam.parse_slam_config("{", "text")
    bad = tmp_path / "bad.json"
    bad.write_text('{"mapping": {"iterations": "many"}}')
    with pytest.raises(hierslam.Error, match="mapping.iterations"):
        hierslam.load_config(str(bad))
    with pytest.raises(hierslam.Error):
        hierslam.SynthScene(frames=2, width=4, height=4)
