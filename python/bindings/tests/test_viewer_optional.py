"""hierslam without its `viewer` extra (the Rerun SDK): the package works, and hierslam.viz and
run_slam(viewer=...) say how to install it before doing anything. (With the extra installed,
the python.viewer suite, python/viz_tests, covers the viewer.)"""
import importlib.util
import os

import pytest

import hierslam

from conftest import cheap_config

pytestmark = pytest.mark.skipif(importlib.util.find_spec("rerun") is not None,
                                reason="the Rerun SDK is installed here")


def test_viz_names_the_extra():
    with pytest.raises(ImportError, match=r'pip install "\./python\[viewer\]"'):
        import hierslam.viz  # noqa: F401


def test_run_slam_with_a_viewer_fails_before_running(tiny_sequence, tmp_path):
    ds = hierslam.open_dataset("replica", *tiny_sequence, max_frames=2)
    out = tmp_path / "run"
    with pytest.raises(ImportError, match=r"\[viewer\]"):
        hierslam.run_slam(ds, cheap_config(), str(out), viewer="save:" + str(tmp_path / "x.rrd"), progress=False)
    assert not out.exists()
    # Without a viewer the same call runs, and on_step sees every frame and the maps (and no
    # F without semantics: test_slam.py has the semantic run's).
    seen = []
    hierslam.run_slam(ds, cheap_config(), str(out), progress=False,
                      on_step=lambda f, r, pose, m, head: seen.append((f.index, r.mapped, pose.shape, m is not None,
                                                                       head)))
    assert [(i, mapped == has_map) for i, mapped, _, has_map, _ in seen] == [(0, True), (1, True)]
    assert all(shape == (4, 4) for _, _, shape, _, _ in seen)
    assert all(head is None for *_, head in seen)
    assert os.path.isfile(out / "frames.jsonl") and os.path.isfile(out / "camera.json")
