"""A short SLAM run from Python on a generated tiny sequence: streaming step(), track() and
map() as its two halves, localize(), Slam.run(), run_slam() with its outputs, and the metrics."""
import os

import numpy as np
import pytest

import hierslam
from conftest import REPO, cheap_config


def test_config_from_dict_and_fields():
    c = cheap_config()
    assert c.tracking.iterations == 30 and c.mapping.map_every == 2
    assert c.tracking.optimizer == "adam" and c.mapping.lr_means == pytest.approx(1e-4)  # defaults kept
    c.mapping.window = 7  # nested fields are references into the config
    assert c.mapping.window == 7 and '"window": 7' in c.to_json()


def test_streaming_step_track_and_metrics(tiny_sequence):
    root, seq = tiny_sequence
    ds = hierslam.open_dataset("replica", root, seq)
    slam = hierslam.Slam(cheap_config(), ds.intrinsics, num_frames=len(ds))
    reports = []
    for i, frame in enumerate(ds):
        if i == 3:
            before = slam.trajectory
            size = len(slam.gaussian_map)
            t = slam.localize(frame)  # evaluation only: nothing changes
            assert t.world_to_camera.shape == (4, 4) and t.iterations == 30
            assert slam.frames_processed == 3 and len(slam.gaussian_map) == size
            np.testing.assert_array_equal(slam.trajectory, before)
        reports.append(slam.step(frame))
    assert [r.index for r in reports] == list(range(6))
    assert not reports[0].tracked and all(r.tracked for r in reports[1:])
    assert reports[0].mapped and reports[0].keyframe
    assert reports[4].keyframe  # the second-to-last frame: num_frames was given
    traj = slam.trajectory
    assert traj.shape == (6, 4, 4)
    gt = np.stack([ds.ground_truth(i) for i in range(6)])
    err = np.linalg.norm(np.linalg.inv(traj)[:, :3, 3] - gt[:, :3, 3], axis=1)
    assert err.max() < 0.02, err  # metres; frame 0 is anchored at its ground truth
    m = slam.metrics()
    assert m["frames"] == 6 and m["num_gaussians"] == len(slam.gaussian_map) > 0
    assert m["ate_rmse_cm"] < 2.0 and m["failed_tracks"] == 0
    # the map renders the last frame back
    last = ds[5]
    out = slam.gaussian_map.render(intrinsics=ds.intrinsics, world_to_camera=traj[5])
    valid = last.depth > 0
    assert hierslam.psnr(out["color"], last.color) > 15
    assert np.abs(out["depth"][valid] - last.depth[valid]).mean() < 0.1
    with pytest.raises(hierslam.Error, match="expected frame 6"):
        slam.step(ds[0])


def test_track_then_map_equals_step(tiny_sequence):
    root, seq = tiny_sequence
    ds = hierslam.open_dataset("replica", root, seq, max_frames=4)
    whole = hierslam.Slam(cheap_config(), ds.intrinsics, num_frames=len(ds))
    split = hierslam.Slam(cheap_config(), ds.intrinsics, num_frames=len(ds))
    with pytest.raises(hierslam.Error, match="no frame tracked yet"):
        split.map()
    for frame in ds:
        whole.step(frame)
        r = split.track(frame)
        assert not r.mapped and split.frames_processed == frame.index + 1
        if split.mapping_due(frame.index):
            m = split.map()
            assert m.mapped and m.index == frame.index and m.mapping_iterations > 0
            assert split.reports[-1].mapped  # merged into the frame's report
    np.testing.assert_array_equal(split.trajectory, whole.trajectory)
    np.testing.assert_array_equal(split.gaussian_map.means, whole.gaussian_map.means)
    # an extra mapping step on demand changes the map
    before = split.gaussian_map.colors.copy()
    split.map()
    assert not np.array_equal(before, split.gaussian_map.colors)


def test_streaming_without_length_skips_the_last_extra_keyframe(tiny_sequence):
    root, seq = tiny_sequence
    ds = hierslam.open_dataset("replica", root, seq, max_frames=5)
    slam = hierslam.Slam(cheap_config(), ds.intrinsics)  # num_frames = 0: streaming
    reports = slam.run(ds, progress=False)
    assert [r.keyframe for r in reports] == [True, False, True, False, False]


def test_run_slam_writes_the_outputs(tiny_sequence, tmp_path, capsys):
    root, seq = tiny_sequence
    ds = hierslam.open_dataset("replica", root, seq)
    seen = []
    out = str(tmp_path / "run")
    r = hierslam.run_slam(ds, cheap_config(), out, progress=True,
                          on_frame=lambda rep, done, total: seen.append((rep.index, done, total)))
    assert not r.stopped and r.frames_done == 6
    assert seen == [(i, i + 1, 6) for i in range(6)]
    assert r["frames"] == 6 and r["ate_rmse_cm"] < 2.0 and "psnr_db" in r.values
    for f in ("traj_est.txt", "metrics.json", "map.ply", "config.json"):
        assert os.path.exists(os.path.join(out, f)), f
    assert len(hierslam.read_tum_trajectory(os.path.join(out, "traj_est.txt"))) == 6
    assert len(hierslam.load_map_ply(os.path.join(out, "map.ply"))) == r["num_gaussians"]
    assert "frame 6/6" in capsys.readouterr().err


def test_semantic_slam_with_a_flat_tree(tiny_sequence):
    root, seq = tiny_sequence
    ds = hierslam.open_dataset("replica", root, seq, max_frames=3)
    tree = hierslam.Tree.flat(ds.classes)
    slam = hierslam.Slam(cheap_config(), ds.intrinsics, len(ds), tree=tree)
    reports = slam.run(ds, progress=False)
    assert len(reports) == 3
    m = slam.gaussian_map
    assert m.semantic_dims == tree.dims and m.semantics.shape == (len(m), tree.dims)
    out = m.render(intrinsics=ds.intrinsics, world_to_camera=slam.trajectory[-1])
    assert out["semantics"].shape == (96, 128, tree.dims)


def test_on_step_gets_f_after_each_mapping_step(tiny_sequence, tmp_path):
    """on_step's fifth argument: F (a LinearHead copy) after each mapping step of a semantic run,
    None otherwise; the last one is the run's semantic_head.json."""
    import json
    tree_file = os.path.join(REPO, "data", "trees", "replica.json")
    ds = hierslam.open_dataset("replica", *tiny_sequence, max_frames=4)
    out = str(tmp_path / "run")
    seen = []
    hierslam.run_slam(ds, cheap_config(), out, progress=False, semantic_mode="hier", tree=tree_file,
                      on_step=lambda f, r, pose, m, head: seen.append((r.mapped, head)))
    tree = hierslam.Tree.load(tree_file)
    assert [mapped for mapped, _ in seen] == [True, True, False, True]  # frame 0, (t + 1) % 2 == 0
    assert [head is not None for _, head in seen] == [mapped for mapped, _ in seen]
    heads = [head for _, head in seen if head is not None]
    assert all((h.classes, h.dims) == (tree.num_classes, tree.dims) for h in heads)
    assert not np.array_equal(heads[0].weights, heads[1].weights)  # trained between the steps: copies
    with open(os.path.join(out, "semantic_head.json")) as f:
        final = np.asarray(json.load(f)["weights_row_major_then_bias"], np.float32)
    k, d = tree.num_classes, tree.dims
    assert np.array_equal(heads[-1].weights, final[:k * d].reshape(k, d))
    assert np.array_equal(heads[-1].bias, final[k * d:])
