"""GaussianMap: buffers as numpy views (no copy), their lifetime, growth guarded under live
views, add/remove/copy, PLY files, seeding from depth."""
import gc

import numpy as np
import pytest

import hierslam
from conftest import CAMERA, random_scene


def filled(n=20, d=2):
    s = random_scene(n=n, d=d, seed=2)
    m = hierslam.GaussianMap(d)
    assert m.add(s["means"], s["log_radii"], s["colors"], s["opacity_logits"], s["semantics"]) == n
    return m, s


def test_views_share_the_buffers():
    m, s = filled()
    assert len(m) == m.size() == 20 and m.semantic_dims == 2
    a, b = m.means, m.means
    assert np.shares_memory(a, b) and a.dtype == np.float32 and a.shape == (20, 3)
    assert m.log_radii.shape == (20,) and m.colors.shape == (20, 3)
    assert m.opacity_logits.shape == (20,) and m.semantics.shape == (20, 2)
    np.testing.assert_allclose(m.means, s["means"], rtol=1e-6)
    before = m.render(**CAMERA, world_to_camera=np.eye(4))["color"]
    m.colors[:] = 0.0  # writes through the view
    after = m.render(**CAMERA, world_to_camera=np.eye(4))["color"]
    assert before.max() > 0 and after.max() == 0
    m.colors = np.ones((20, 3))  # assignment copies in
    assert m.colors.min() == 1.0
    with pytest.raises(ValueError, match="colors"):
        m.colors = np.ones((19, 3))


def test_a_view_keeps_the_map_alive():
    m, s = filled()
    v = m.means
    del m
    gc.collect()
    np.testing.assert_allclose(v, s["means"], rtol=1e-6)  # still the map's memory, still valid


def test_growth_under_live_views_is_refused():
    m, s = filled()
    m.resize(m.capacity)
    v = m.log_radii
    sl = v[2:5]  # a view of the view counts too (its base chain holds the owner)
    del v
    assert m.live_views == 1
    with pytest.raises(hierslam.Error, match="view"):
        m.add([0.0, 0.0, 1.0], -3.0, [1.0, 1.0, 1.0], 0.0)
    del sl
    assert m.live_views == 0
    m.add([0, 0, 1], -3, [1, 1, 1], 0)  # integers are taken as numbers by add
    m.reserve(1000)
    v = m.means
    m.add(np.zeros((10, 3)), np.zeros(10), np.zeros((10, 3)), np.zeros(10))  # within capacity: fine
    assert v.base is not None


def test_remove_if_copy_append_and_d0():
    m, _ = filled()
    c = m.copy()
    flags = np.zeros(20, bool)
    flags[::2] = True
    assert m.remove_if(flags) == 10 and len(m) == 10
    assert len(c) == 20
    np.testing.assert_array_equal(m.means, c.means[1::2])
    m.append(c)
    assert len(m) == 30
    with pytest.raises(ValueError, match="semantic_dims"):
        m.append(hierslam.GaussianMap(0))
    e = hierslam.GaussianMap()
    assert e.semantics.shape == (0, 0) and e.means.shape == (0, 3)
    e.add([0.0, 0.0, 2.0], -2.0, [0.5, 0.5, 0.5], 1.0)
    assert e.semantics.shape == (1, 0)
    with pytest.raises(ValueError, match="semantics"):
        e.add([0.0, 0.0, 2.0], -2.0, [0.5, 0.5, 0.5], 1.0, [[1.0, 2.0]])


def test_ply_round_trip(tmp_path):
    m, _ = filled(d=3)
    path = str(tmp_path / "m.ply")
    hierslam.save_map_ply(path, m)
    back = hierslam.GaussianMap.load_ply(path)
    assert len(back) == 20 and back.semantic_dims == 3
    for k in ("means", "log_radii", "opacity_logits", "semantics"):
        np.testing.assert_array_equal(getattr(back, k), getattr(m, k))
    np.testing.assert_allclose(back.colors, m.colors, atol=1e-6)


def test_add_from_depth():
    h, w = 12, 16
    color = np.full((h, w, 3), 0.5)
    depth = np.full((h, w), 2.0)
    depth[0, :] = 0  # invalid
    k = hierslam.Intrinsics(10, 10, 7.5, 5.5, w, h)
    m = hierslam.GaussianMap(4)
    assert m.add_from_depth(color, depth, k, np.eye(4)) == (h - 1) * w
    np.testing.assert_allclose(m.means[:, 2], 2.0, rtol=1e-6)
    np.testing.assert_allclose(np.exp(m.log_radii), 0.2, rtol=1e-5)
    assert 0 <= m.semantics.min() and m.semantics.max() < 1
    mask = np.zeros((h, w), bool)
    mask[5, 5] = True
    assert m.add_from_depth(color, depth, k, np.eye(4), mask=mask) == 1
