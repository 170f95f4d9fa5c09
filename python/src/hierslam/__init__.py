"""hierslam from Python: the C++ engine's rasterizer and gradients, Gaussian maps, dataset
readers, the synthetic scene and whole SLAM runs (docs/formats.md "Python arrays").

    import numpy as np, hierslam
    out = hierslam.render(means, log_radii, colors, opacity_logits,
                          intrinsics=(fx, fy, cx, cy), width=W, height=H,
                          world_to_camera=np.eye(4))
    out["color"]          # (H, W, 3) float32

    ds = hierslam.open_dataset("replica", "data/synth", "room0", downscale=0.5)
    slam = hierslam.Slam(hierslam.load_config("configs/replica.json"), ds.intrinsics, len(ds))
    slam.run(ds)          # or: for frame in ds: slam.step(frame)
    slam.trajectory, slam.gaussian_map, slam.metrics()

Every failure of the library raises hierslam.Error (a RuntimeError) with the C++ message;
wrong array shapes raise ValueError and wrong dtypes TypeError, naming the argument.

The viewer, hierslam.viz (command ``hierslam-view``), shows a run in Rerun, live
(``run_slam(..., viewer="spawn")``) or from its folder; it is an optional extra
(``pip install "./python[viewer]"``) that nothing else here needs.

The class-hierarchy builder is the separate package ``hierslam_tree`` of the same
distribution (command ``hierslam-tree``); it does not need this extension.
"""
from __future__ import annotations

import json as _json
import os as _os
from typing import Any, Mapping, Union

try:
    from . import _core
except ImportError as _e:  # pragma: no cover - the message is the point
    raise ImportError(
        "hierslam: the compiled extension hierslam._core is missing or does not load "
        f"({_e}). Install the package with `pip install ./python` from the repository, or build "
        "the CMake target hierslam_python and put <build>/python on PYTHONPATH."
    ) from _e

from ._core import (  # noqa: F401  (re-exported)
    AteResult,
    ClassInfo,
    Dataset,
    Error,
    Frame,
    FrameReport,
    GaussianMap,
    Intrinsics,
    LinearHead,
    MappingConfig,
    RunMetrics,
    Slam,
    SlamConfig,
    StampedPose,
    SynthScene,
    SynthView,
    TrackingConfig,
    TrackingResult,
    Tree,
    TreeClass,
    TreeNode,
    builtin_replica_classes,
    compute_ate,
    depth_l1,
    load_map_ply,
    load_slam_config,
    parse_slam_config,
    open_dataset,
    predict_constant_velocity,
    psnr,
    read_class_list,
    read_tum_trajectory,
    render,
    render_backward,
    save_color_png,
    save_depth_png,
    save_map_ply,
    save_panel_png,
    se3_exp,
    se3_inverse,
    se3_left_update,
    se3_log,
    ssim,
    write_synth_sequence,
    write_tum_trajectory,
)

__version__ = "0.1.0"


def load_config(source: Union[str, "_os.PathLike[str]", Mapping[str, Any]]) -> SlamConfig:
    """Read a SLAM config: a path to a config JSON (see configs/), or a dict of the same shape
    (e.g. ``{"tracking": {"iterations": 20}, "mapping": {"map_every": 2}}``).

    Keys not given keep the defaults; an unknown key, a value of the wrong type or out of
    range raises hierslam.Error naming the key (and the file).
    """
    if isinstance(source, Mapping):
        return _core.parse_slam_config(_json.dumps(dict(source)), "config dict")
    return _core.load_slam_config(_os.fspath(source))


def run_slam(dataset: Dataset, config: SlamConfig, out_dir: str, *, viewer: Any = None,
             on_step: Any = None, **options: Any) -> RunMetrics:
    """Run SLAM over every frame of `dataset` as hierslam_run does, writing its outputs into
    out_dir (the C++ run; the options of hierslam._core.run_slam: resume, backend,
    semantic_mode, tree, decoder, progress, on_frame, on_step).

    viewer: watch the run live in Rerun (the optional extra ``pip install "./python[viewer]"``):
    ``"spawn"`` (the native viewer), ``"serve"`` (the web viewer on 127.0.0.1), ``"save:PATH.rrd"``
    (a recording file), or a ``hierslam.viz.Logger``. It logs every frame's camera, images, the
    map rendered at the estimate (with semantics: its prediction, argmax of F, and its levels,
    decoded with the run's decoder) and the statistics, and the map after each mapping step; a
    given on_step(frame, report, world_to_camera, gaussian_map, head) is still called.
    """
    if viewer is None:
        return _core.run_slam(dataset, config, _os.fspath(out_dir), on_step=on_step, **options)
    from . import viz  # ImportError with the install hint when Rerun is missing

    logger = viewer if isinstance(viewer, viz.Logger) else viz.Logger.open(
        viewer, name=_os.path.basename(_os.path.normpath(_os.fspath(out_dir))))
    tree = Tree.load(options["tree"]) if options.get("semantic_mode", "none") != "none" and options.get("tree") else None
    gt = [dataset.ground_truth(i) for i in range(len(dataset))]
    logger.log_setup(dataset.intrinsics, tree=tree, ground_truth=[g for g in gt if g is not None],
                     decoder=options.get("decoder", "path_head"))

    def step(frame, report, world_to_camera, gaussian_map, head):
        logger.on_step(frame, report, world_to_camera, gaussian_map, head)
        if on_step is not None:
            on_step(frame, report, world_to_camera, gaussian_map, head)

    metrics = _core.run_slam(dataset, config, _os.fspath(out_dir), on_step=step, **options)
    logger.flush()
    return metrics


__all__ = [name for name in dir() if not name.startswith("_")
           and name not in ("annotations", "Any", "Mapping", "Union")]
