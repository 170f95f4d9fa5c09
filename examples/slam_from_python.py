#!/usr/bin/env python3
"""Run SLAM on a generated sequence from Python and show the renders.

    python3 -m pip install ./python            # or: PYTHONPATH=build/python
    python3 examples/slam_from_python.py --frames 12 --width 160 --height 120

Generates a small Replica-layout sequence (the scene of hierslam_synth), runs the SLAM
system frame by frame, then renders the map from the estimated poses and draws input vs
render (colour and depth) for a few frames and the trajectory against the ground truth with
matplotlib. Without a display (no $DISPLAY) the figure is saved as a PNG in --out; without
matplotlib, panels are written with hierslam.save_panel_png instead.
"""
import argparse
import os
import sys

import numpy as np

import hierslam


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="runs/python-example", help="output folder (default: %(default)s)")
    p.add_argument("--frames", type=int, default=12, help="frames to generate (default: %(default)s)")
    p.add_argument("--width", type=int, default=160, help="image width (default: %(default)s)")
    p.add_argument("--height", type=int, default=120, help="image height (default: %(default)s)")
    p.add_argument("--seed", type=int, default=1, help="scene seed (default: %(default)s)")
    p.add_argument("--config", default=None,
                   help="a config JSON (default: a cheap config for small images)")
    p.add_argument("--no-show", action="store_true", help="save the figure, never open a window")
    return p.parse_args(argv)


def cheap_config():
    """Fewer iterations than configs/replica.json: seconds per frame on small images."""
    return hierslam.load_config({
        "tracking": {"iterations": 30},
        "mapping": {"iterations": 15, "first_frame_iterations": 100, "map_every": 2,
                    "keyframe_every": 3, "window": 5},
        "run": {"checkpoint_every": 0},
    })


def main(argv=None):
    args = parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    data = os.path.join(args.out, "data")
    print(f"[example] generating {args.frames} frames of {args.width}x{args.height} in {data}")
    hierslam.write_synth_sequence(data, "room", frames=args.frames, width=args.width,
                                  height=args.height, seed=args.seed)
    dataset = hierslam.open_dataset("replica", data, "room")
    config = hierslam.load_config(args.config) if args.config else cheap_config()

    slam = hierslam.Slam(config, dataset.intrinsics, num_frames=len(dataset))
    slam.run(dataset, progress=True)  # the same as: for frame in dataset: slam.step(frame)
    metrics = slam.metrics()
    print("[example] " + ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                                   for k, v in metrics.items()))

    # Render the map from the estimated poses of a few frames.
    gmap = slam.gaussian_map
    traj = slam.trajectory  # world-to-camera
    shown = sorted({0, len(dataset) // 2, len(dataset) - 1})
    rows = []
    for i in shown:
        frame = dataset[i]
        out = gmap.render(intrinsics=dataset.intrinsics, world_to_camera=traj[i])
        rows.append((i, frame, out, hierslam.psnr(out["color"], frame.color)))
    est = np.linalg.inv(traj)[:, :3, 3]
    gt = np.stack([dataset.ground_truth(i) for i in range(len(dataset))])[:, :3, 3]

    path = os.path.join(args.out, "slam_from_python.png")
    try:
        import matplotlib  # lazily: the bindings themselves do not need it
    except ImportError:
        panels = []
        for i, frame, out, _ in rows:
            hierslam.save_panel_png(os.path.join(args.out, f"frame{i:06d}.png"),
                                    [frame.color, np.clip(out["color"], 0, 1)], ["input", "render"])
            panels.append(f"frame{i:06d}.png")
        print(f"[example] matplotlib not installed: wrote {', '.join(panels)} in {args.out}")
        return 0

    headless = args.no_show or not os.environ.get("DISPLAY")
    if headless:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dmax = max(float(f.depth.max()) for _, f, _, _ in rows)
    fig, axes = plt.subplots(len(rows), 5, figsize=(17, 2.9 * len(rows)), squeeze=False)
    for r, (i, frame, out, p) in enumerate(rows):
        ax = axes[r]
        ax[0].imshow(frame.color)
        ax[0].set_title(f"frame {i}: input")
        ax[1].imshow(np.clip(out["color"], 0, 1))
        ax[1].set_title(f"render, PSNR {p:.1f} dB")
        ax[2].imshow(frame.depth, cmap="turbo", vmin=0, vmax=dmax)
        ax[2].set_title("input depth")
        ax[3].imshow(out["depth"], cmap="turbo", vmin=0, vmax=dmax)
        ax[3].set_title("render depth")
        ax[4].imshow(out["silhouette"], cmap="gray", vmin=0, vmax=1)
        ax[4].set_title("silhouette")
        for a in ax:
            a.axis("off")
    fig.suptitle(f"hierslam from Python: {len(dataset)} frames, ATE RMSE "
                 f"{metrics.get('ate_rmse_cm', float('nan')):.2f} cm, {metrics['num_gaussians']} Gaussians")
    fig.tight_layout()

    fig2, ax = plt.subplots(figsize=(5, 5))
    ax.plot(gt[:, 0], gt[:, 2], "k--", label="ground truth")
    ax.plot(est[:, 0], est[:, 2], "r-", label="estimate")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.axis("equal")
    ax.legend()
    ax.set_title("camera centres, top view")

    if headless:
        fig.savefig(path, dpi=80)
        fig2.savefig(os.path.join(args.out, "trajectory.png"), dpi=80)
        print(f"[example] wrote {path} and {os.path.join(args.out, 'trajectory.png')}")
    else:
        plt.show()
    return 0


if __name__ == "__main__":
    sys.exit(main())
