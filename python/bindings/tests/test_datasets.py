"""Dataset readers and the generator: frames as numpy arrays, ground truth, intrinsics."""
import numpy as np
import pytest

import hierslam


def test_generated_sequence_reads_back(tiny_sequence):
    root, seq = tiny_sequence
    ds = hierslam.open_dataset("replica", root, seq)
    assert len(ds) == 6 and ds.kind == "replica" and ds.has_labels
    k = ds.intrinsics
    assert (k.width, k.height) == (128, 96) and k.fx == pytest.approx(64)
    f = ds[0]
    assert f.color.shape == (96, 128, 3) and f.color.dtype == np.float32
    assert f.depth.shape == (96, 128) and f.depth.dtype == np.float32
    assert f.labels.shape == (96, 128) and f.labels.dtype == np.int32
    assert 0 <= f.color.min() and f.color.max() <= 1 and f.depth.max() > 0
    assert f.gt_camera_to_world.shape == (4, 4)
    np.testing.assert_allclose(f.gt_camera_to_world, ds.ground_truth(0))
    assert ds[-1].index == 5
    with pytest.raises(IndexError):
        ds[6]
    assert [fr.index for fr in ds] == list(range(6))
    assert np.shares_memory(f.depth, f.depth)  # a view of the frame, not a copy per access

    scene = hierslam.SynthScene(frames=6, width=128, height=96, seed=3)
    np.testing.assert_allclose(scene.camera_to_world(0), f.gt_camera_to_world, atol=1e-6)
    direct = scene.frame(0)
    np.testing.assert_allclose(direct.depth, f.depth, atol=2e-4)  # 16-bit PNG quantisation
    np.testing.assert_array_equal(direct.labels, f.labels)
    assert np.abs(direct.color - f.color).mean() < 0.03  # JPEG


def test_downscale_and_max_frames(tiny_sequence):
    root, seq = tiny_sequence
    ds = hierslam.open_dataset("replica", root, seq, downscale=0.5, max_frames=3, load_labels=False)
    assert len(ds) == 3 and ds[0].color.shape == (48, 64, 3) and ds[0].labels is None
    assert ds.intrinsics.width == 64


def test_frame_from_arrays_and_tum_files(tmp_path):
    k = hierslam.Intrinsics(20, 20, 7.5, 5.5, 16, 12)
    f = hierslam.Frame(np.zeros((12, 16, 3)), np.ones((12, 16)), k, index=3,
                       labels=np.ones((12, 16), np.int64), gt_camera_to_world=np.eye(4))
    assert f.index == 3 and f.timestamp == 3 and f.labels.dtype == np.int32
    f.depth[:] = 2.0
    assert f.depth.max() == 2.0
    with pytest.raises(ValueError, match="depth"):
        hierslam.Frame(np.zeros((12, 16, 3)), np.ones((11, 16)), k)
    with pytest.raises(ValueError, match="intrinsics"):
        hierslam.Frame(np.zeros((12, 17, 3)), np.ones((12, 17)), k)
    path = str(tmp_path / "traj.txt")
    T = hierslam.se3_exp(np.array([0.1, 0.2, 0.3, 0.01, 0.02, 0.03]))
    hierslam.write_tum_trajectory(path, [hierslam.StampedPose(0.5, T)])
    back = hierslam.read_tum_trajectory(path)
    assert back[0].timestamp == 0.5
    np.testing.assert_allclose(back[0].camera_to_world, T, atol=1e-6)
