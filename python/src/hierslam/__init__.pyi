"""Type stubs of the hierslam package (the extension hierslam._core re-exported, plus load_config)."""
from __future__ import annotations

import os
from typing import Any, Callable, Mapping, Optional, Union

import numpy as np
import numpy.typing as npt

from ._core import (
    AteResult as AteResult,
    ClassInfo as ClassInfo,
    Dataset as Dataset,
    Error as Error,
    Frame as Frame,
    FrameReport as FrameReport,
    GaussianMap as GaussianMap,
    Intrinsics as Intrinsics,
    LinearHead as LinearHead,
    MappingConfig as MappingConfig,
    RunMetrics as RunMetrics,
    Slam as Slam,
    SlamConfig as SlamConfig,
    StampedPose as StampedPose,
    SynthScene as SynthScene,
    SynthView as SynthView,
    TrackingConfig as TrackingConfig,
    TrackingResult as TrackingResult,
    Tree as Tree,
    TreeClass as TreeClass,
    TreeNode as TreeNode,
    builtin_replica_classes as builtin_replica_classes,
    compute_ate as compute_ate,
    depth_l1 as depth_l1,
    load_map_ply as load_map_ply,
    load_slam_config as load_slam_config,
    parse_slam_config as parse_slam_config,
    open_dataset as open_dataset,
    predict_constant_velocity as predict_constant_velocity,
    psnr as psnr,
    read_class_list as read_class_list,
    read_tum_trajectory as read_tum_trajectory,
    render as render,
    render_backward as render_backward,
    save_color_png as save_color_png,
    save_depth_png as save_depth_png,
    save_map_ply as save_map_ply,
    save_panel_png as save_panel_png,
    se3_exp as se3_exp,
    se3_inverse as se3_inverse,
    se3_left_update as se3_left_update,
    se3_log as se3_log,
    ssim as ssim,
    write_synth_sequence as write_synth_sequence,
    write_tum_trajectory as write_tum_trajectory,
)

__version__: str

def load_config(source: Union[str, os.PathLike[str], Mapping[str, Any]]) -> SlamConfig:
    """Read a SLAM config from a JSON path or a dict of the same shape."""

def run_slam(dataset: Dataset, config: SlamConfig, out_dir: Union[str, os.PathLike[str]], *,
             viewer: Any = None,
             on_step: Optional[Callable[[Frame, FrameReport, npt.NDArray[np.float64], Optional[GaussianMap],
                                       Optional[LinearHead]], None]] = None,
             resume: bool = False, backend: str = "cpu", semantic_mode: str = "none", tree: str = "",
             decoder: str = "path_head", progress: bool = True,
             on_frame: Optional[Callable[[FrameReport, int, int], None]] = None) -> RunMetrics:
    """Run SLAM over `dataset` as hierslam_run does; viewer ("spawn", "serve", "save:PATH.rrd" or a
    hierslam.viz.Logger) watches it live in Rerun."""
