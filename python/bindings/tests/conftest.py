"""Shared fixtures of the bindings suite (the python.bindings ctest; see tests/python/).

`import hierslam` must give the compiled package: ctest points PYTHONPATH at
<build>/python (the module and a copy of python/src/hierslam/); by hand:
    PYTHONPATH=build/python python3 -m pytest python/bindings/tests
"""
import os

import numpy as np
import pytest

import hierslam

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", "..", ".."))

if not hasattr(hierslam, "render"):  # pragma: no cover
    raise ImportError(f"{hierslam.__file__}: not the compiled hierslam package")


def random_scene(n=60, d=0, seed=0, dtype=np.float64):
    """Gaussians in front of a 64x48 camera at the origin (some at the border, some behind)."""
    rng = np.random.default_rng(seed)
    means = np.column_stack([rng.uniform(-1.2, 1.2, n), rng.uniform(-0.9, 0.9, n),
                             rng.uniform(1.0, 3.0, n)])
    means[:3, 2] = [-0.5, 0.01, 0.2]  # behind the camera, inside the near plane, close
    scene = dict(
        means=means.astype(dtype),
        log_radii=rng.uniform(np.log(0.03), np.log(0.15), n).astype(dtype),
        colors=rng.uniform(0, 1, (n, 3)).astype(dtype),
        opacity_logits=rng.uniform(-1.0, 3.0, n).astype(dtype),
        semantics=rng.uniform(0, 1, (n, d)).astype(dtype) if d > 0 else None,
    )
    return scene


CAMERA = dict(intrinsics=(55.0, 52.0, 31.7, 23.4), width=64, height=48)


def camera_pose(seed=1):
    """A small rigid motion of the camera (world-to-camera)."""
    rng = np.random.default_rng(seed)
    return hierslam.se3_exp(np.concatenate([rng.normal(0, 0.05, 3), rng.normal(0, 0.03, 3)]))


@pytest.fixture(scope="session")
def tiny_sequence(tmp_path_factory):
    """A generated Replica-layout sequence: 6 frames of 128x96 (root, seq)."""
    root = str(tmp_path_factory.mktemp("synth"))
    hierslam.write_synth_sequence(root, "room", frames=6, width=128, height=96, seed=3)
    return root, "room"


def cheap_config(**mapping):
    """Few iterations, same machinery (as tests/slam/test_run.cpp)."""
    m = {"iterations": 15, "first_frame_iterations": 100, "map_every": 2, "keyframe_every": 3,
         "window": 5}
    m.update(mapping)
    return hierslam.load_config({"tracking": {"iterations": 30}, "mapping": m,
                                 "run": {"checkpoint_every": 0}})
