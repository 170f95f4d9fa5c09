#!/usr/bin/env python3
"""The peer benchmark: hierslam against Open3D's RGB-D odometry on the same frames, one run.

Open3D runs frame-to-frame RGB-D odometry (hybrid photometric + geometric term, default
OdometryOption), chained from frame 0's ground truth, as people use it for a quick trajectory.
hierslam runs `hierslam_run` with a config. Both read the frames through hierslam's dataset
readers (same crop, scale and depth), both trajectories are scored with hierslam's ATE (rigid
alignment, true RMSE), and one JSON line is printed:

  {"sequence": ..., "frames": N, "config": ..., "open3d": {"ate_rmse_cm", "seconds_per_frame"},
   "hierslam": {...}, "ate_ratio": ours / theirs, "time_ratio": ours / theirs}

Timing: Open3D's seconds per frame cover building its RGB-D images from the loaded frames and
the odometry; hierslam's is its wall time per frame from metrics.json, which includes reading
the files, so the time ratio leans slightly against hierslam.

Open3D is a benchmark-only dependency (`pip install open3d-cpu`); the engine, its tests and CI
never need it. Usage (from the repository root, after building build/):

  python3 bench/vs_open3d.py --dataset icl --data-root ../shared/data --seq icl_nuim_livingroom1 \\
      --config configs/icl_fast.json [--max-frames N] [--out runs/vs-open3d]
"""
import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def import_hierslam(build_dir):
    sys.path.insert(0, os.path.join(build_dir, "python"))
    try:
        import hierslam  # noqa: F401
    except ImportError as e:
        sys.exit(f"vs_open3d: cannot import hierslam from {build_dir}/python ({e}); build the project first")
    return hierslam


def import_open3d():
    try:
        import open3d as o3d
    except ImportError:
        sys.exit("vs_open3d: Open3D is not installed; `pip install open3d-cpu` (benchmark only)")
    return o3d


def open3d_odometry(o3d, dataset, frames):
    """Frame-to-frame hybrid RGB-D odometry chained from frame 0's ground truth.

    Returns the camera-to-world poses and the seconds per frame (frames 1 .. N-1 averaged)."""
    K = dataset.intrinsics
    intrinsic = o3d.camera.PinholeCameraIntrinsic(K.width, K.height, K.fx, K.fy, K.cx, K.cy)
    option = o3d.pipelines.odometry.OdometryOption()
    jacobian = o3d.pipelines.odometry.RGBDOdometryJacobianFromHybridTerm()

    def rgbd(frame):
        color = o3d.geometry.Image(np.ascontiguousarray((frame.color * 255).astype(np.uint8)))
        depth = o3d.geometry.Image(np.ascontiguousarray(frame.depth.astype(np.float32)))
        # depth is in metres already; Open3D's default truncation (3 m) is kept, as its users do.
        return o3d.geometry.RGBDImage.create_from_color_and_depth(
            color, depth, depth_scale=1.0, convert_rgb_to_intensity=True)

    first = dataset.load(0)
    gt0 = first.gt_camera_to_world if first.gt_camera_to_world is not None else np.eye(4)
    poses = [np.array(gt0)]
    previous = None
    seconds = []
    failures = 0
    for i in range(frames):
        frame = first if i == 0 else dataset.load(i)
        t0 = time.perf_counter()
        current = rgbd(frame)
        if previous is not None:
            # source = frame i, target = frame i-1: the result maps i's coordinates into i-1's.
            ok, T_prev_cur, _ = o3d.pipelines.odometry.compute_rgbd_odometry(
                current, previous, intrinsic, np.eye(4), jacobian, option)
            if not ok:
                failures += 1
                T_prev_cur = np.eye(4)  # what a user's loop does: keep the last pose
            poses.append(poses[-1] @ T_prev_cur)
            seconds.append(time.perf_counter() - t0)
        previous = current
    return np.array(poses), (float(np.median(seconds)) if seconds else 0.0), \
        (float(np.mean(seconds)) if seconds else 0.0), failures


def ate_cm(hierslam, estimate, dataset, frames):
    gt = []
    for i in range(frames):
        g = dataset.ground_truth(i)
        gt.append(np.full((4, 4), np.nan) if g is None else np.array(g))
    return 100 * hierslam.compute_ate(np.array(estimate), np.array(gt)).rmse


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--dataset", required=True, help="replica, tum, icl or scannet")
    p.add_argument("--data-root", required=True)
    p.add_argument("--seq", required=True)
    p.add_argument("--config", required=True, help="hierslam config JSON")
    p.add_argument("--max-frames", type=int, default=-1)
    p.add_argument("--build-dir", default=os.path.join(ROOT, "build"))
    p.add_argument("--out", default=os.path.join(ROOT, "runs", "vs-open3d"))
    args = p.parse_args()
    if args.max_frames == 0 or args.max_frames < -1:
        p.error("--max-frames must be -1 (all) or at least 1")

    hierslam = import_hierslam(args.build_dir)
    o3d = import_open3d()
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    with open(args.config) as f:
        config = json.load(f)
    dataset = hierslam.open_dataset(args.dataset, args.data_root, args.seq,
                                    downscale=config.get("downscale", 1.0),
                                    crop_edge=config.get("crop_edge", 0), max_frames=args.max_frames)
    frames = len(dataset)

    # hierslam first, in its own process (its threads as configured by OMP_NUM_THREADS).
    out = os.path.abspath(args.out)
    cmd = [os.path.join(args.build_dir, "bin", "hierslam_run"), "--dataset", args.dataset,
           "--data-root", args.data_root, "--seq", args.seq, "--config", args.config,
           "--max-frames", str(frames), "--out", out, "--overwrite", "--quiet"]
    run = subprocess.run(cmd, capture_output=True, text=True)
    if run.returncode != 0:
        sys.exit(f"vs_open3d: hierslam_run failed ({run.returncode}):\n{run.stderr}")
    with open(os.path.join(out, "metrics.json")) as f:
        ours = json.load(f)
    ours_est = [np.array(p.camera_to_world) for p in hierslam.read_tum_trajectory(os.path.join(out, "traj_est.txt"))]
    ours_ate = ate_cm(hierslam, ours_est, dataset, frames)

    poses, o3d_median, o3d_mean, failures = open3d_odometry(o3d, dataset, frames)
    theirs_ate = ate_cm(hierslam, poses, dataset, frames)

    result = {
        "sequence": f"{args.dataset}/{args.seq}", "frames": frames, "config": args.config,
        "open3d": {"ate_rmse_cm": round(theirs_ate, 4), "seconds_per_frame": round(o3d_mean, 4),
                   "median_seconds_per_frame": round(o3d_median, 4), "odometry_failures": failures},
        "hierslam": {"ate_rmse_cm": round(ours_ate, 4), "metrics_ate_rmse_cm": round(ours["ate_rmse_cm"], 4),
                     "seconds_per_frame": round(ours["seconds_per_frame"], 4),
                     "tracking_renders_per_frame": round(ours["tracking_renders_per_frame"], 2),
                     "psnr_db": round(ours.get("psnr_db", float("nan")), 2)},
        "ate_ratio": round(ours_ate / theirs_ate, 3) if theirs_ate > 0 else None,
        "time_ratio": round(ours["seconds_per_frame"] / o3d_mean, 3) if o3d_mean > 0 else None,
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
