"""render() / render_backward() through Python against an independent brute force (the
rules of README "The rasterizer", in float64 NumPy, as tests/raster/brute_force.h), the C++
map path, and central finite differences of render() itself."""
import numpy as np
import pytest

import hierslam
from conftest import CAMERA, camera_pose, random_scene


def brute_force(scene, intrinsics, width, height, world_to_camera, near=0.05):
    """Every Gaussian against every pixel, front to back, in float64. Returns the images and a
    mask of the pixels where a threshold decision is marginal (may flip in float32)."""
    fx, fy, cx, cy = intrinsics
    R, t = world_to_camera[:3, :3], world_to_camera[:3, 3]
    pc = scene["means"].astype(np.float64) @ R.T + t
    D = 0 if scene["semantics"] is None else scene["semantics"].shape[1]
    px, py = np.meshgrid(np.arange(width, dtype=np.float64), np.arange(height, dtype=np.float64))
    color = np.zeros((height, width, 3))
    depth = np.zeros((height, width))
    sil = np.zeros((height, width))
    sem = np.zeros((height, width, D))
    T = np.ones((height, width))
    done = np.zeros((height, width), bool)
    marginal = np.zeros((height, width), bool)
    order = sorted([i for i in range(len(pc)) if pc[i, 2] >= near], key=lambda i: np.float32(pc[i, 2]))
    for i in order:
        x, y, z = pc[i]
        r2 = np.exp(2 * float(scene["log_radii"][i]))
        # J taken with x/z, y/z clamped to 1.3 x the image's extent from the principal point
        tx = min(max(x / z, -1.3 * (cx + 0.5) / fx), 1.3 * (width - 0.5 - cx) / fx)
        ty = min(max(y / z, -1.3 * (cy + 0.5) / fy), 1.3 * (height - 0.5 - cy) / fy)
        a = r2 * (fx * fx / z**2) * (1 + tx * tx) + 0.3
        b = r2 * fx * fy * tx * ty / z**2
        c = r2 * (fy * fy / z**2) * (1 + ty * ty) + 0.3
        det = a * c - b * b
        A, B, C = c / det, -b / det, a / det
        o = 1 / (1 + np.exp(-float(scene["opacity_logits"][i])))
        dx, dy = fx * x / z + cx - px, fy * y / z + cy - py
        power = 0.5 * (A * dx * dx + C * dy * dy) + B * dx * dy
        marginal |= np.abs(power - 4.5) < 1e-4
        alpha = np.minimum(0.99, o * np.exp(-power))
        marginal |= (power <= 4.5) & (np.abs(alpha - 1 / 255) < 1e-5)
        live = ~done & (power <= 4.5) & (alpha >= 1 / 255)
        nextT = T * (1 - alpha)
        marginal |= live & (np.abs(nextT - 1e-4) < 1e-7)
        stop = live & (nextT < 1e-4)
        done |= stop
        live &= ~stop
        w = np.where(live, alpha * T, 0.0)
        color += w[..., None] * scene["colors"][i]
        depth += w * z
        sil += w
        if D:
            sem += w[..., None] * scene["semantics"][i]
        T = np.where(live, nextT, T)
    return dict(color=color, depth=depth, silhouette=sil, semantics=sem), marginal


@pytest.mark.parametrize("d", [0, 5])
def test_forward_matches_brute_force(d):
    scene = random_scene(n=80, d=d, seed=d)
    pose = camera_pose()
    out = hierslam.render(**scene, **CAMERA, world_to_camera=pose)
    assert out["color"].shape == (48, 64, 3) and out["color"].dtype == np.float32
    assert out["depth"].shape == (48, 64) and out["silhouette"].shape == (48, 64)
    assert ("semantics" in out) == (d > 0)
    ref, marginal = brute_force(scene, CAMERA["intrinsics"], 64, 48, pose)
    assert ref["silhouette"].max() > 0.5  # the scene is seen
    for key in out:
        diff = np.abs(out[key] - ref[key])
        if diff.ndim == 3:
            diff = diff.max(axis=2)
        bad = (diff > 2e-4 * max(1.0, np.abs(ref[key]).max())) & ~marginal
        # a threshold decision may still flip near a threshold in float32 (as the C++ test)
        assert bad.mean() < 0.005, (key, bad.sum(), diff.max())


def test_float64_and_float32_inputs_render_the_same():
    s64 = random_scene(seed=4)
    s32 = {k: (None if v is None else v.astype(np.float32)) for k, v in s64.items()}
    a = hierslam.render(**s64, **CAMERA, world_to_camera=np.eye(4))
    b = hierslam.render(**s32, **CAMERA, world_to_camera=np.eye(4))
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])


def test_array_path_equals_map_path_and_ply_round_trip(tmp_path):
    scene = random_scene(d=3, seed=5)
    pose = camera_pose(2)
    m = hierslam.GaussianMap(3)
    m.add(scene["means"], scene["log_radii"], scene["colors"], scene["opacity_logits"], scene["semantics"])
    path = str(tmp_path / "map.ply")
    m.save_ply(path)
    loaded = hierslam.load_map_ply(path)
    a = hierslam.render(**scene, **CAMERA, world_to_camera=pose)
    b = m.render(**CAMERA, world_to_camera=pose)
    c = loaded.render(intrinsics=hierslam.Intrinsics(*CAMERA["intrinsics"], 64, 48), world_to_camera=pose)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
        np.testing.assert_allclose(a[k], c[k], atol=1e-6)  # PLY stores colour as f_dc: a rounding
    ga = hierslam.render_backward(**scene, **CAMERA, world_to_camera=pose, grad_color=np.ones((48, 64, 3)))
    gb = m.render_backward(**CAMERA, world_to_camera=pose, grad_color=np.ones((48, 64, 3)))
    for k in ga:
        np.testing.assert_array_equal(ga[k], gb[k])


def loss_weights(d, seed=7):
    rng = np.random.default_rng(seed)
    w = dict(grad_color=rng.normal(size=(48, 64, 3)), grad_depth=rng.normal(size=(48, 64)),
             grad_silhouette=rng.normal(size=(48, 64)))
    if d:
        w["grad_semantics"] = rng.normal(size=(48, 64, d))
    return w


def loss(out, w):
    """L = sum of the weights times the outputs (so dL/d(output) = the weights)."""
    total = np.sum(out["color"].astype(np.float64) * w["grad_color"])
    total += np.sum(out["depth"].astype(np.float64) * w["grad_depth"])
    total += np.sum(out["silhouette"].astype(np.float64) * w["grad_silhouette"])
    if "grad_semantics" in w:
        total += np.sum(out["semantics"].astype(np.float64) * w["grad_semantics"])
    return total


def smooth_scene(d):
    """A few large Gaussians whose 3-sigma ellipses cover the whole image, with opacities that
    keep every alpha above 1/255 and the transmittance above 1e-4, and depths well apart: no
    threshold of the blend is crossed under the steps of the finite differences, so the render
    is a smooth function of every input there (a truncated Gaussian's edge is a jump, which
    the analytic gradient rightly leaves out and a finite difference would pick up)."""
    rng = np.random.default_rng(11)
    n = 4
    means = np.column_stack([rng.uniform(-0.15, 0.15, n), rng.uniform(-0.1, 0.1, n),
                             [2.0, 2.4, 2.8, 3.2]])
    return dict(means=means, log_radii=np.log(rng.uniform(0.8, 1.0, n)),
                colors=rng.uniform(0.2, 0.8, (n, 3)), opacity_logits=rng.uniform(0.5, 1.5, n),
                semantics=rng.uniform(0, 1, (n, d)) if d else None)


@pytest.mark.parametrize("d", [0, 4])
def test_gradients_match_finite_differences(d):
    scene = smooth_scene(d)
    pose = camera_pose(3)
    w = loss_weights(d)
    g = hierslam.render_backward(**scene, **CAMERA, world_to_camera=pose, **w)
    assert g["pose"].shape == (6,) and g["pose"].dtype == np.float64
    assert g["means"].shape == (4, 3) and g["log_radii"].shape == (4,)
    assert ("semantics" in g) == (d > 0)

    def L(s=scene, T=pose):
        return loss(hierslam.render(**s, **CAMERA, world_to_camera=T), w)

    # pose: left perturbation exp(xi^) T_cw, translation first
    h = 1e-3
    for k in range(6):
        xi = np.zeros(6)
        xi[k] = h
        fd = (L(T=hierslam.se3_left_update(xi, pose)) - L(T=hierslam.se3_left_update(-xi, pose))) / (2 * h)
        assert fd == pytest.approx(g["pose"][k], rel=2e-2, abs=2e-2 * np.abs(g["pose"]).max()), k

    # parameters: a few entries of each
    params = ["means", "log_radii", "colors", "opacity_logits"] + (["semantics"] if d else [])
    for name in params:
        ref = np.abs(g[name]).max()
        for idx in [(0,), (2,), (3,)]:
            arr = scene[name]
            full = idx + (1,) if arr.ndim == 2 else idx
            step = 1e-3
            plus = {k: (None if v is None else v.copy()) for k, v in scene.items()}
            minus = {k: (None if v is None else v.copy()) for k, v in scene.items()}
            plus[name][full] += step
            minus[name][full] -= step
            fd = (L(s=plus) - L(s=minus)) / (2 * step)
            assert fd == pytest.approx(g[name][full], rel=3e-2, abs=1e-2 * ref), (name, full)


def test_missing_gradients_are_zero():
    scene = random_scene(seed=8)
    g = hierslam.render_backward(**scene, **CAMERA, world_to_camera=np.eye(4))
    for k in ("means", "log_radii", "colors", "opacity_logits", "pose"):
        assert not np.any(g[k])


def test_intrinsics_object_gives_size():
    scene = random_scene(seed=9)
    k = hierslam.Intrinsics(*CAMERA["intrinsics"], 64, 48)
    a = hierslam.render(**scene, intrinsics=k, world_to_camera=np.eye(4))
    b = hierslam.render(**scene, **CAMERA, world_to_camera=np.eye(4))
    np.testing.assert_array_equal(a["color"], b["color"])


def test_vulkan_backend_matches_cpu():
    """backend="vulkan" (lavapipe in CI) renders and differentiates as the CPU backend."""
    scene = random_scene(n=200, d=3, seed=11)
    pose = camera_pose(1)
    try:
        gpu = hierslam.render(**scene, **CAMERA, world_to_camera=pose, backend="vulkan")
    except hierslam.Error as e:  # a build or a machine without Vulkan
        pytest.skip(f"no Vulkan backend here: {e}")
    cpu = hierslam.render(**scene, **CAMERA, world_to_camera=pose, backend="cpu")
    for k in cpu:
        np.testing.assert_allclose(gpu[k], cpu[k], rtol=1e-5, atol=1e-5, err_msg=k)
    w = {"grad_color": np.full((48, 64, 3), 0.5, np.float32), "grad_depth": np.full((48, 64), -0.25, np.float32)}
    gg = hierslam.render_backward(**scene, **CAMERA, world_to_camera=pose, backend="vulkan", **w)
    gc = hierslam.render_backward(**scene, **CAMERA, world_to_camera=pose, backend="cpu", **w)
    for k in gc:
        scale = max(1e-6, float(np.abs(gc[k]).max()))
        np.testing.assert_allclose(gg[k], gc[k], rtol=1e-4, atol=1e-4 * scale, err_msg=k)
