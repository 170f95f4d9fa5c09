"""Logging a SLAM run to a Rerun recording, frame by frame: what the live viewer and
hierslam-view share. It logs what the engine produced; the renders it shows are the engine's
own (GaussianMap.render)."""
from __future__ import annotations

from typing import Optional, Sequence

import numpy as np
import rerun as rr

from . import entities as E
from .layout import default_blueprint
from .map_points import DEFAULT_POINT_BUDGET, map_points
from .recording import open_recording

def _class_descriptions(pairs) -> rr.AnnotationContext:
    """(id, name) pairs as annotations; without colours of their own, the viewer colours the ids
    from its palette."""
    return rr.AnnotationContext([rr.ClassDescription(info=rr.AnnotationInfo(id=int(i), label=str(n)))
                                 for i, n in pairs])


class Logger:
    """Logs one run into `recording` (a rerun.RecordingStream; Logger.open makes one).

    Call log_setup once, then per frame log_frame (or log_step with a hierslam.Slam), and
    log_map after each mapping step (and set_head with F, when there is one). `point_budget` bounds the map's points (a deterministic
    subsample); `render_every` renders the map at the estimate every that many frames (0: never)
    for the rendered images.
    """

    def __init__(self, recording: rr.RecordingStream, *, point_budget: int = DEFAULT_POINT_BUDGET,
                 render_every: int = 1):
        if point_budget <= 0:
            raise ValueError(f"point_budget must be positive, got {point_budget}")
        if render_every < 0:
            raise ValueError(f"render_every must be >= 0, got {render_every}")
        self.rec = recording
        self.point_budget = point_budget
        self.render_every = render_every
        self.tree = None
        self.decoder = "path"
        self.intrinsics = None
        self._head = None  # F (a hierslam.LinearHead) as of the last mapping step
        self._class_ids = None  # class index k -> class id (F's rows are the tree's classes in order)
        self._class_paths = None  # class id -> its node per level (the flat mode's levels)
        self._centres: list = []
        self._map = None  # the last map logged, which tracking uses until the next mapping step
        self._keyframes = 0  # counted from the reports where the caller gives no count

    @classmethod
    def open(cls, viewer: str, **kwargs) -> "Logger":
        """A Logger on a new recording sent to `viewer` ("spawn", "serve", "save:PATH.rrd")."""
        name = kwargs.pop("name", None)
        return cls(open_recording(viewer, name=name), **kwargs)

    # ------------------------------------------------------------------ static parts
    def log_setup(self, intrinsics, *, tree=None, ground_truth: Optional[Sequence[np.ndarray]] = None,
                  decoder: str = "path") -> None:
        """The camera's intrinsics, the class tree's annotations (a hierslam.Tree) and the
        ground-truth path (camera-to-world poses), which do not change over the run. `decoder`
        decodes the levels ("path", "path_head" once set_head gave F, "greedy"), as the run does."""
        self.intrinsics = intrinsics
        self.tree = tree
        self.decoder = decoder
        if tree is not None:
            self._class_ids = np.array([c.id for c in tree.classes], dtype=np.int64)
            self._class_paths = _class_path_table(tree)
        self.rec.send_blueprint(default_blueprint(tree.num_levels if tree is not None else 0))
        if tree is not None:
            self.rec.log(E.CLASSES, _class_descriptions((c.id, c.name) for c in tree.classes), static=True)
            nodes = _class_descriptions((n.id, n.name) for n in tree.nodes)
            self.rec.log(E.LEVELS, nodes, static=True)
            self.rec.log(E.MAP_LEVELS, nodes, static=True)
        if ground_truth:
            centres = np.array([np.asarray(p)[:3, 3] for p in ground_truth], dtype=np.float32)
            self.rec.log(E.PATH_GROUND_TRUTH, rr.LineStrips3D([centres], colors=[(80, 200, 80)]), static=True)

    # ------------------------------------------------------------------ per frame
    def log_frame(self, index: int, world_to_camera: np.ndarray, *, color=None, depth=None, labels=None,
                  report=None, seconds: Optional[float] = None, gaussians: Optional[int] = None,
                  keyframes: Optional[int] = None) -> None:
        """Frame `index`: the camera at the estimate, its path so far, the input images (colour
        (H, W, 3) in [0, 1], depth (H, W) metres, labels (H, W) class ids), the map rendered at
        the estimate (every render_every frames, once a map was logged) and the statistics of
        its FrameReport (`report`, a hierslam.FrameReport or a frames.jsonl record)."""
        self.rec.set_time(E.TIMELINE, sequence=int(index))
        camera_to_world = np.linalg.inv(np.asarray(world_to_camera, dtype=np.float64))
        self.rec.log(E.CAMERA, rr.Transform3D(translation=camera_to_world[:3, 3], mat3x3=camera_to_world[:3, :3]))
        if self.intrinsics is not None:
            k = self.intrinsics
            # Rerun puts pixel (0, 0)'s corner at 0, the engine (OpenCV) its centre: + 0.5.
            self.rec.log(E.CAMERA, rr.Pinhole(focal_length=[k.fx, k.fy], principal_point=[k.cx + 0.5, k.cy + 0.5],
                                              width=k.width, height=k.height, image_plane_distance=0.1))
        self._centres.append(camera_to_world[:3, 3].astype(np.float32))
        self.rec.log(E.PATH_ESTIMATE, rr.LineStrips3D([np.array(self._centres)], colors=[(230, 90, 40)]))
        if color is not None:
            self.rec.log(E.INPUT_COLOR, rr.Image(_to_uint8(color)))
        if depth is not None:
            self.rec.log(E.INPUT_DEPTH, rr.DepthImage(np.asarray(depth, dtype=np.float32), meter=1.0))
        if labels is not None and self.tree is not None:
            self.rec.log(E.LABELS, rr.SegmentationImage(np.asarray(labels).astype(np.uint16)))
        if self._map is not None and self.render_every and index % self.render_every == 0:
            self._log_render(world_to_camera)
        if report is not None:
            self._log_report(index, report)
        if seconds is not None:
            self.rec.log(E.SECONDS_PER_FRAME, rr.Scalars(float(seconds)))
        if gaussians is not None:
            self.rec.log(E.GAUSSIANS, rr.Scalars(float(gaussians)))
        if keyframes is not None:
            self.rec.log(E.KEYFRAMES, rr.Scalars(float(keyframes)))

    def _log_report(self, index: int, report) -> None:
        r = _ReportView(report)
        if r.tracked:
            if np.isfinite(r.tracking_loss):
                self.rec.log(E.TRACKING_LOSS, rr.Scalars(float(r.tracking_loss)))
            self.rec.log(E.TRACKING_ITERATIONS, rr.Scalars(float(r.tracking_iterations)))
            if r.tracking_failed:
                self.rec.log(E.EVENTS, rr.TextLog(f"frame {index}: tracking failed: {r.tracking_failure}",
                                                  level=rr.TextLogLevel.WARN))
        if r.mapped:
            self.rec.log(E.EVENTS, rr.TextLog(
                f"frame {index}: mapping step, {r.mapping_iterations} iterations, "
                f"+{r.gaussians_added} -{r.gaussians_pruned} Gaussians", level=rr.TextLogLevel.INFO))

    def _log_render(self, world_to_camera) -> None:
        out = self._map.render(intrinsics=self.intrinsics, world_to_camera=np.asarray(world_to_camera))
        self.rec.log(E.RENDER_COLOR, rr.Image(_to_uint8(out["color"])))
        self.rec.log(E.RENDER_DEPTH, rr.DepthImage(out["depth"], meter=1.0))
        if self.tree is None or "semantics" not in out:
            return
        prediction = self._predict(out["semantics"])
        if prediction is not None:
            self.rec.log(E.PREDICTION, rr.SegmentationImage(prediction.astype(np.uint16)))
        levels = None
        if self._decodes(self._map):
            decoder, head = self._level_decoder()
            levels = np.asarray(self.tree.decode(out["semantics"], decoder, head=head))
        elif prediction is not None:
            levels = self._class_paths[prediction]  # flat mode: the levels of the predicted class
        if levels is not None:
            for level in range(levels.shape[-1]):
                self.rec.log(E.LEVEL.format(level), rr.SegmentationImage(levels[..., level].astype(np.uint16)))

    # ------------------------------------------------------------------ F
    def set_head(self, head) -> None:
        """F (a hierslam.LinearHead) as trained so far: the prediction of the following renders,
        and the path_head decoder's scores."""
        if head is not None and self.tree is not None and head.classes != self.tree.num_classes:
            raise ValueError(f"the head has {head.classes} classes and the tree '{self.tree.name}' "
                             f"{self.tree.num_classes}: not the run's tree")
        self._head = head

    def _predict(self, semantics) -> Optional[np.ndarray]:
        """The class id per pixel of argmax_k (W h + b)_k (ties: the lower k), as the run's
        evaluation predicts; None without F, or for a map whose channels are not F's inputs."""
        h = np.asarray(semantics, dtype=np.float32)
        if self._head is None or h.shape[-1] != self._head.dims:
            return None
        logits = h @ np.asarray(self._head.weights).T + np.asarray(self._head.bias)
        return self._class_ids[np.argmax(logits, axis=-1)]

    def _level_decoder(self):
        """The decoder of the levels and the head it needs: the run's, or "path" while there is no F."""
        if self.decoder == "path_head":
            return ("path_head", self._head) if self._head is not None else ("path", None)
        return self.decoder, None

    # ------------------------------------------------------------------ the map
    def log_map(self, gaussian_map, *, keep_for_renders: bool = True) -> None:
        """The map at the current frame: its points (at most point_budget) with the Gaussians'
        colours and radii and, with a tree, one entity per level coloured by node. The map is
        kept to render the following frames (keep_for_renders)."""
        decoder, head = self._level_decoder()
        pts = map_points(gaussian_map, self.point_budget, self.tree if self._decodes(gaussian_map) else None,
                         decoder=decoder, head=head)
        self.rec.log(E.MAP, rr.Points3D(pts["positions"], colors=pts["colors"], radii=pts["radii"]))
        if "levels" in pts:
            for level in range(pts["levels"].shape[1]):
                self.rec.log(E.MAP_LEVEL.format(level), rr.Points3D(
                    pts["positions"], radii=pts["radii"], class_ids=pts["levels"][:, level].astype(np.uint16)))
        if keep_for_renders:
            self._map = gaussian_map

    def _decodes(self, gaussian_map) -> bool:
        # The levels are decoded from embeddings of the tree's own channels (hier mode); a flat
        # map's channels are the classes, whose levels only the run's evaluation gives.
        return self.tree is not None and gaussian_map.semantic_dims == self.tree.dims

    # ------------------------------------------------------------------ with hierslam objects
    def log_step(self, slam, frame, report) -> None:
        """After ``report = slam.step(frame)`` (or track/map) of a hierslam.Slam: the frame
        and, when it mapped, the map (a copy of it)."""
        if self.intrinsics is None:
            self.intrinsics = frame.intrinsics
        if report.mapped:
            self.rec.set_time(E.TIMELINE, sequence=int(report.index))
            self.log_map(slam.gaussian_map)
        self.log_frame(report.index, slam.trajectory[report.index], color=frame.color, depth=frame.depth,
                       labels=frame.labels, report=report, gaussians=len(self._map) if self._map else None,
                       keyframes=slam.keyframe_count)

    def on_step(self, frame, report, world_to_camera, gaussian_map, head=None) -> None:
        """run_slam's on_step callback: the frame, its report, its estimate and, after a mapping
        step, the map and, with semantics, F."""
        if self.intrinsics is None:
            self.intrinsics = frame.intrinsics
        if head is not None:
            self.set_head(head)
        if gaussian_map is not None:
            self.rec.set_time(E.TIMELINE, sequence=int(report.index))
            self.log_map(gaussian_map)
        self._keyframes += int(report.keyframe)
        self.log_frame(report.index, world_to_camera, color=frame.color, depth=frame.depth, labels=frame.labels,
                       report=report, gaussians=len(self._map) if self._map is not None else None,
                       keyframes=self._keyframes, seconds=report.tracking.seconds + report.mapping_seconds)

    def flush(self) -> None:
        self.rec.flush()


def _class_path_table(tree) -> np.ndarray:
    """(max class id + 1, L) int32: the node of each level on each class's path (-1 rows: no class)."""
    table = np.full((max(c.id for c in tree.classes) + 1, tree.num_levels), -1, dtype=np.int32)
    for c in tree.classes:
        table[c.id] = tree.class_path(c.id)
    return table


def _to_uint8(color) -> np.ndarray:
    a = np.asarray(color)
    if a.dtype == np.uint8:
        return a
    return (np.clip(a, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


class _ReportView:
    """The fields of a FrameReport, from the object or from a frames.jsonl record (a dict)."""

    def __init__(self, report):
        if isinstance(report, dict):
            g = report.get
            self.tracked = bool(g("tracked", False))
            loss = g("tracking_loss")
            self.tracking_loss = float("nan") if loss is None else float(loss)
            self.tracking_iterations = int(g("tracking_iterations", 0))
            self.tracking_failed = bool(g("tracking_failed", False))
            self.tracking_failure = str(g("tracking_failure", ""))
            self.mapped = bool(g("mapped", False))
            self.mapping_iterations = int(g("mapping_iterations", 0))
            self.gaussians_added = int(g("gaussians_added", 0))
            self.gaussians_pruned = int(g("gaussians_pruned", 0))
        else:
            t = report.tracking
            self.tracked = report.tracked
            self.tracking_loss = t.final_loss
            self.tracking_iterations = t.iterations
            self.tracking_failed = t.failed
            self.tracking_failure = t.failure
            self.mapped = report.mapped
            self.mapping_iterations = report.mapping_iterations
            self.gaussians_added = report.gaussians_added
            self.gaussians_pruned = report.gaussians_pruned
