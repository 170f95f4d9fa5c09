"""Type stubs of hierslam._core, the pybind11 extension (python/bindings/*.cpp)."""
from __future__ import annotations

import os
from typing import Callable, Iterator, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

_FloatArray = npt.ArrayLike  # float32 or float64 values
_IntrinsicsLike = Union["Intrinsics", Tuple[float, float, float, float], Sequence[float]]
_Path = Union[str, "os.PathLike[str]"]

class Error(RuntimeError):
    """An error of the hierslam library; the message names the file or argument at fault."""

# ----------------------------------------------------------------------------- rendering

class Intrinsics:
    """Pinhole intrinsics in pixels (OpenCV pixel centres) and the image size."""
    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int
    def __init__(self, fx: float, fy: float, cx: float, cy: float, width: int, height: int) -> None: ...
    def scaled(self, factor: float) -> Intrinsics:
        """Intrinsics of the image resized by `factor` (0.5 halves each side)."""
    def cropped(self, left: int, top: int, new_width: int, new_height: int) -> Intrinsics:
        """Intrinsics of the sub-image whose top-left pixel is (left, top)."""
    def valid(self) -> bool:
        """Positive focal lengths and size, finite centre."""
    @property
    def K(self) -> npt.NDArray[np.float64]:
        """The 3x3 camera matrix."""

def se3_exp(xi: _FloatArray) -> npt.NDArray[np.float64]:
    """exp of the twist xi = (rho, phi), translation first: a (4, 4) rigid transform."""
def se3_log(T: _FloatArray) -> npt.NDArray[np.float64]:
    """The twist (6,) of a rigid transform."""
def se3_inverse(T: _FloatArray) -> npt.NDArray[np.float64]:
    """Inverse of a rigid transform."""
def se3_left_update(xi: _FloatArray, T: _FloatArray) -> npt.NDArray[np.float64]:
    """exp(xi^) T, the left update of the pose-gradient convention."""

def render(means: _FloatArray, log_radii: _FloatArray, colors: _FloatArray,
           opacity_logits: _FloatArray, semantics: Optional[_FloatArray] = None, *,
           intrinsics: _IntrinsicsLike, width: Optional[int] = None, height: Optional[int] = None,
           world_to_camera: _FloatArray, backend: str = "cpu") -> dict[str, npt.NDArray[np.float32]]:
    """Render Gaussians given as arrays ((N, 3), (N,), (N, 3), (N,), (N, D) or None) from one
    camera. Returns {"color": (H, W, 3), "depth": (H, W), "silhouette": (H, W)} plus
    "semantics" (H, W, D) when D > 0. ValueError / TypeError name a bad argument."""

def render_backward(means: _FloatArray, log_radii: _FloatArray, colors: _FloatArray,
                    opacity_logits: _FloatArray, semantics: Optional[_FloatArray] = None, *,
                    intrinsics: _IntrinsicsLike, width: Optional[int] = None,
                    height: Optional[int] = None, world_to_camera: _FloatArray,
                    backend: str = "cpu", grad_color: Optional[_FloatArray] = None,
                    grad_depth: Optional[_FloatArray] = None,
                    grad_silhouette: Optional[_FloatArray] = None,
                    grad_semantics: Optional[_FloatArray] = None) -> dict[str, np.ndarray]:
    """Gradients of a loss through render(): a missing grad_* is zero. Returns "means" (N, 3),
    "log_radii" (N,), "colors" (N, 3), "opacity_logits" (N,), "semantics" (N, D) when D > 0,
    and "pose" (6,) float64 = dL/dxi at xi = 0 (left update, translation first)."""

def psnr(a: _FloatArray, b: _FloatArray) -> float:
    """PSNR in dB with peak 1."""
def ssim(a: _FloatArray, b: _FloatArray) -> float:
    """Mean SSIM (11x11 Gaussian window)."""
def depth_l1(rendered: _FloatArray, observed: _FloatArray) -> float:
    """Mean |rendered - observed| (metres) where both depths are valid."""
def save_color_png(path: str, rgb: _FloatArray) -> None:
    """Write an (H, W, 3) image in [0, 1] as an 8-bit PNG."""
def save_depth_png(path: str, depth: _FloatArray, max_depth: float) -> None:
    """Write an (H, W) depth (metres) through the turbo colour map."""
def save_panel_png(path: str, images: Sequence[_FloatArray], labels: Sequence[str] = ...) -> None:
    """Write (H, W, 3) images side by side as a PNG, optionally labelled."""

# ----------------------------------------------------------------------------- maps

class GaussianMap:
    """Isotropic 3D Gaussians; the array properties are float32 numpy views of the map's
    buffers (no copy; a view keeps the map alive; growth past `capacity` is refused while a
    view is alive)."""
    means: npt.NDArray[np.float32]
    """(N, 3) view: world-frame centres, metres."""
    log_radii: npt.NDArray[np.float32]
    """(N,) view: natural log of the radii."""
    colors: npt.NDArray[np.float32]
    """(N, 3) view: RGB in [0, 1]."""
    opacity_logits: npt.NDArray[np.float32]
    """(N,) view: opacity logits."""
    semantics: npt.NDArray[np.float32]
    """(N, D) view: semantic embeddings."""
    def __init__(self, semantic_dims: int = 0) -> None: ...
    def __len__(self) -> int: ...
    def size(self) -> int:
        """Number of Gaussians."""
    @property
    def semantic_dims(self) -> int: ...
    @property
    def capacity(self) -> int: ...
    @property
    def live_views(self) -> int: ...
    @property
    def parameter_bytes(self) -> int: ...
    @property
    def semantic_bytes(self) -> int: ...
    def reserve(self, n: int) -> None: ...
    def clear(self) -> None: ...
    def resize(self, n: int) -> None: ...
    def add(self, means: _FloatArray, log_radii: _FloatArray, colors: _FloatArray,
            opacity_logits: _FloatArray, semantics: Optional[_FloatArray] = None) -> int:
        """Append one Gaussian or N of them; returns the number added."""
    def append(self, other: GaussianMap) -> None: ...
    def remove_if(self, remove: npt.ArrayLike) -> int:
        """Remove the Gaussians flagged true ((N,) bools); returns the number removed."""
    def copy(self) -> GaussianMap: ...
    def render(self, *, intrinsics: _IntrinsicsLike, width: Optional[int] = None,
               height: Optional[int] = None, world_to_camera: _FloatArray,
               backend: str = "cpu") -> dict[str, npt.NDArray[np.float32]]: ...
    def render_backward(self, *, intrinsics: _IntrinsicsLike, width: Optional[int] = None,
                        height: Optional[int] = None, world_to_camera: _FloatArray,
                        backend: str = "cpu", grad_color: Optional[_FloatArray] = None,
                        grad_depth: Optional[_FloatArray] = None,
                        grad_silhouette: Optional[_FloatArray] = None,
                        grad_semantics: Optional[_FloatArray] = None) -> dict[str, np.ndarray]: ...
    def add_from_depth(self, color: _FloatArray, depth: _FloatArray, intrinsics: Intrinsics,
                       camera_to_world: _FloatArray, mask: Optional[npt.ArrayLike] = None,
                       seed: int = 0) -> int:
        """One Gaussian per pixel with valid depth (and mask); returns the number added."""
    def save_ply(self, path: str) -> None: ...
    @staticmethod
    def load_ply(path: str) -> GaussianMap: ...

def load_map_ply(path: str) -> GaussianMap: ...
def save_map_ply(path: str, map: GaussianMap) -> None: ...

# ----------------------------------------------------------------------------- datasets

class ClassInfo:
    id: int
    name: str
    def __init__(self, id: int, name: str) -> None: ...

def read_class_list(path: str) -> list[ClassInfo]: ...
def builtin_replica_classes() -> list[ClassInfo]: ...

class Frame:
    """One RGB-D frame; color/depth/labels are numpy views of its images."""
    index: int
    timestamp: float
    intrinsics: Intrinsics
    color: npt.NDArray[np.float32]
    """(H, W, 3) RGB in [0, 1]."""
    depth: npt.NDArray[np.float32]
    """(H, W) metres, 0 = invalid."""
    labels: Optional[npt.NDArray[np.int32]]
    """(H, W) class ids, or None."""
    gt_camera_to_world: Optional[npt.NDArray[np.float64]]
    """(4, 4) ground truth, or None."""
    def __init__(self, color: _FloatArray, depth: _FloatArray, intrinsics: Intrinsics, *,
                 index: int = 0, labels: Optional[npt.ArrayLike] = None,
                 gt_camera_to_world: Optional[_FloatArray] = None,
                 timestamp: Optional[float] = None) -> None: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...

class Dataset:
    """An RGB-D sequence: len(d), d[i], iteration yield Frames."""
    @property
    def kind(self) -> str: ...
    @property
    def path(self) -> str: ...
    @property
    def intrinsics(self) -> Intrinsics: ...
    @property
    def has_labels(self) -> bool: ...
    @property
    def classes(self) -> list[ClassInfo]: ...
    @property
    def notes(self) -> list[str]: ...
    def __len__(self) -> int: ...
    def __getitem__(self, i: int) -> Frame: ...
    def __iter__(self) -> Iterator[Frame]: ...
    def load(self, i: int) -> Frame: ...
    def ground_truth(self, i: int) -> Optional[npt.NDArray[np.float64]]: ...
    def timestamp(self, i: int) -> float: ...

def open_dataset(kind: str, root: str, sequence: str, *, downscale: float = 1.0,
                 crop_edge: int = 0, stride: int = 1, max_frames: int = -1,
                 load_labels: bool = True) -> Dataset:
    """Open <root>/<sequence> as a "replica", "scannet", "tum" or "icl" dataset."""

class StampedPose:
    timestamp: float
    camera_to_world: npt.NDArray[np.float64]
    def __init__(self, timestamp: float, camera_to_world: _FloatArray) -> None: ...

def read_tum_trajectory(path: str) -> list[StampedPose]: ...
def write_tum_trajectory(path: str, poses: Sequence[StampedPose]) -> None: ...

class SynthView:
    @property
    def color(self) -> npt.NDArray[np.float32]: ...
    @property
    def depth(self) -> npt.NDArray[np.float32]: ...
    @property
    def labels(self) -> npt.NDArray[np.int32]: ...
    @property
    def camera_to_world(self) -> npt.NDArray[np.float64]: ...

class SynthScene:
    """The procedural indoor scene of hierslam_synth and its ray caster."""
    def __init__(self, *, frames: int = 100, width: int = 320, height: int = 240, seed: int = 1,
                 classes: Optional[Sequence[ClassInfo]] = None) -> None: ...
    @property
    def frames(self) -> int: ...
    @property
    def intrinsics(self) -> Intrinsics: ...
    @property
    def classes(self) -> list[ClassInfo]: ...
    def __len__(self) -> int: ...
    def camera_to_world(self, frame: int) -> npt.NDArray[np.float64]: ...
    def render(self, frame: int) -> SynthView: ...
    def render_pose(self, camera_to_world: _FloatArray) -> SynthView: ...
    def frame(self, i: int) -> Frame:
        """Frame i with ground truth, without writing files."""

def write_synth_sequence(out_dir: str, seq: str, *, frames: int = 100, width: int = 320,
                         height: int = 240, seed: int = 1,
                         classes: Optional[Sequence[ClassInfo]] = None,
                         progress: bool = False) -> str:
    """Write a Replica-layout sequence to <out_dir>/<seq>/; returns out_dir."""

class TreeNode:
    id: int
    name: str
    level: int
    parent: int
    index: int

class TreeClass:
    id: int
    name: str
    leaf: int

class Tree:
    """A class hierarchy (docs/formats.md, "Class-tree file"): D = sum(levels) channels."""
    def __init__(self) -> None: ...
    @staticmethod
    def load(path: str) -> Tree: ...
    @staticmethod
    def parse(json_text: str, source: str = "tree") -> Tree: ...
    @staticmethod
    def flat(classes: Sequence[ClassInfo], name: str = "flat") -> Tree: ...
    @property
    def name(self) -> str: ...
    @property
    def levels(self) -> list[int]: ...
    @property
    def num_levels(self) -> int: ...
    @property
    def dims(self) -> int: ...
    @property
    def num_classes(self) -> int: ...
    @property
    def nodes(self) -> list[TreeNode]: ...
    @property
    def classes(self) -> list[TreeClass]: ...
    def level_offset(self, level: int) -> int: ...
    def children(self, node_id: int) -> list[int]: ...
    def class_path(self, class_id: int) -> list[int]: ...
    def leaf_class(self, node_id: int) -> int: ...
    def encode(self, class_ids: npt.ArrayLike) -> npt.NDArray[np.float32]:
        """Target codes (..., D) of class ids."""
    def decode(self, h: _FloatArray, decoder: str = "path", *,
               head: Optional[LinearHead] = None) -> npt.NDArray[np.int32]:
        """Root-to-leaf node ids (..., L) of embeddings (..., D): the best path (with F's logits at
        the leaves for "path_head", which needs head), or greedy top down."""

class LinearHead:
    """F, the semantics' linear head (D -> K): logits = weights @ h + bias."""
    def __init__(self, weights: _FloatArray, bias: _FloatArray) -> None: ...
    @property
    def dims(self) -> int: ...
    @property
    def classes(self) -> int: ...
    @property
    def weights(self) -> npt.NDArray[np.float32]: ...
    @property
    def bias(self) -> npt.NDArray[np.float32]: ...

# ----------------------------------------------------------------------------- SLAM

class TrackingConfig:
    optimizer: str
    iterations: int
    depth_weight: float
    color_weight: float
    silhouette_threshold: float
    lr_translation: float
    lr_rotation: float
    robust_scale: float
    pyramid_levels: int
    pixel_stride: int
    align: bool
    align_levels: int
    align_iterations: int
    align_max_depth_diff: float
    min_visible_fraction: float
    loss_jump: float
    def __init__(self) -> None: ...

class MappingConfig:
    iterations: int
    first_frame_iterations: int
    map_every: int
    keyframe_every: int
    keyframe_memory_mb: float
    semantic_pixels: int
    semantic_every: int
    semantic_init: str
    window: int
    overlap_pixels: int
    overlap_border: int
    lr_means: float
    lr_colors: float
    lr_opacity: float
    lr_log_radii: float
    lr_semantics: float
    depth_weight: float
    color_weight: float
    ssim_weight: float
    semantic_weight: float
    densify_silhouette: float
    densify_depth_factor: float
    prune_opacity: float
    prune_radius_factor: float
    prune_iterations: list[int]
    def __init__(self) -> None: ...

class SlamConfig:
    tracking: TrackingConfig
    mapping: MappingConfig
    downscale: float
    crop_edge: int
    eval_every: int
    checkpoint_every: int
    seed: int
    source: str
    def __init__(self) -> None: ...
    def to_json(self) -> str: ...

def load_slam_config(path: str) -> SlamConfig: ...
def parse_slam_config(text: str, name: str = "config") -> SlamConfig: ...

class TrackingResult:
    @property
    def world_to_camera(self) -> npt.NDArray[np.float64]: ...
    initial_loss: float
    final_loss: float
    masked_pixels: int
    valid_pixels: int
    iterations: int
    renders: int
    seconds: float
    failed: bool
    failure: str

class FrameReport:
    index: int
    tracking: TrackingResult
    tracked: bool
    mapped: bool
    keyframe: bool
    gaussians_added: int
    gaussians_pruned: int
    mapping_iterations: int
    mapping_seconds: float
    gaussians_in_view: int
    gaussians_in_map: int
    mapping_final_loss: float
    mapping_semantic_loss: float
    loss_jump: bool

class Slam:
    """The streaming SLAM system: step(frame) tracks and maps when due."""
    def __init__(self, config: SlamConfig, intrinsics: Intrinsics, num_frames: int = 0, *,
                 tree: Optional[Tree] = None, backend: str = "cpu") -> None: ...
    def step(self, frame: Frame) -> FrameReport:
        """Track the next frame and run the mapping step when due."""
    def track(self, frame: Frame) -> FrameReport:
        """Track the next frame without mapping (its pose joins the trajectory)."""
    def map(self) -> FrameReport:
        """Run a mapping step now on the last tracked frame."""
    def mapping_due(self, index: int) -> bool:
        """Whether step() maps after frame `index`."""
    def localize(self, frame: Frame,
                 initial_world_to_camera: Optional[_FloatArray] = None) -> TrackingResult:
        """Track against the current map without changing anything."""
    def run(self, dataset: Dataset, progress: bool = True) -> list[FrameReport]:
        """Step through the remaining frames of `dataset`."""
    @property
    def trajectory(self) -> npt.NDArray[np.float64]:
        """(N, 4, 4) world-to-camera estimates."""
    @property
    def gaussian_map(self) -> GaussianMap:
        """A copy of the current map."""
    @property
    def reports(self) -> list[FrameReport]: ...
    @property
    def config(self) -> SlamConfig: ...
    @property
    def frames_processed(self) -> int: ...
    @property
    def keyframe_count(self) -> int: ...
    @property
    def keyframe_bytes(self) -> int: ...
    @property
    def keyframe_spilled_bytes(self) -> int: ...
    def metrics(self) -> dict[str, float]: ...
    def save_checkpoint(self, path: str) -> None: ...
    def load_checkpoint(self, path: str) -> None: ...

class RunMetrics:
    values: dict[str, float]
    miou_levels_pct: list[float]
    miou_levels_greedy_pct: list[float]
    json: str
    stopped: bool
    frames_done: int
    def __getitem__(self, key: str) -> float: ...

def run_slam(dataset: Dataset, config: SlamConfig, out_dir: str, *, resume: bool = False,
             backend: str = "cpu", semantic_mode: str = "none", tree: str = "",
             decoder: str = "path_head", progress: bool = True,
             on_frame: Optional[Callable[[FrameReport, int, int], None]] = None,
             on_step: Optional[Callable[[Frame, FrameReport, npt.NDArray[np.float64], Optional[GaussianMap],
                                       Optional[LinearHead]], None]] = None) -> RunMetrics:
    """Run SLAM over `dataset` as hierslam_run does, writing its outputs into out_dir."""

class AteResult:
    frames: int
    rmse: float
    mean: float
    max: float
    alignment: npt.NDArray[np.float64]
    errors: list[float]

def compute_ate(estimate: _FloatArray, ground_truth: _FloatArray) -> AteResult:
    """ATE of (N, 4, 4) camera-to-world estimates after rigid alignment."""
def predict_constant_velocity(previous: _FloatArray, last: _FloatArray) -> npt.NDArray[np.float64]: ...
