"""A finished (or running) hierslam_run folder as a recording: trajectories, frames.jsonl,
camera.json, map.ply, the render and semantic panels, metrics.json (the README's run-folder
table; docs/formats.md). Only traj_est.txt is required; what else is missing is said and left
out. A file that is there but unreadable raises RunFolderError naming it."""
from __future__ import annotations

import json
import os
import re
import sys
from typing import Callable, Optional

import numpy as np
import rerun as rr

import hierslam

from . import entities as E
from .logger import Logger

LIVE_MAP = "map_live.ply"  # hierslam_run --live-map: the map after its latest mapping step
LIVE_MAP_FRAME = re.compile(rb"^comment frame (\d+)\r?$", re.MULTILINE)
RENDER_PANEL = re.compile(r"^frame(\d{6})\.png$")
SEMANTIC_IDS_PANEL = re.compile(r"^frame(\d{6})_semantic_ids\.png$")


class RunFolderError(ValueError):
    """A run folder's file is missing or unreadable (the message names it)."""


def _say(msg: str) -> None:
    print(f"[hierslam-view] {msg}", file=sys.stderr)


def read_json(path: str):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except json.JSONDecodeError as e:
        raise RunFolderError(f"{path}: not valid JSON ({e})") from e
    except OSError as e:
        raise RunFolderError(f"{path}: cannot read ({e.strerror})") from e


def read_camera(path: str) -> hierslam.Intrinsics:
    j = read_json(path)
    try:
        k = hierslam.Intrinsics(float(j["fx"]), float(j["fy"]), float(j["cx"]), float(j["cy"]),
                                int(j["width"]), int(j["height"]))
    except (KeyError, TypeError, ValueError) as e:
        raise RunFolderError(f"{path}: expected numbers fx, fy, cx, cy, width, height ({e!r})") from e
    if k.width <= 0 or k.height <= 0 or k.fx <= 0 or k.fy <= 0:
        raise RunFolderError(f"{path}: focal lengths and image size must be positive")
    return k


def read_frame_records(path: str) -> list:
    """frames.jsonl's records in frame order; a last line cut short (a run still writing, or
    killed mid-line) is left out, any other bad line is an error."""
    records = []
    with open(path, encoding="utf-8") as f:
        lines = f.read().split("\n")
    complete = lines[:-1]  # the part after the last newline is not a whole line yet
    for n, line in enumerate(complete, 1):
        if not line.strip():
            continue
        try:
            r = json.loads(line)
        except json.JSONDecodeError as e:
            raise RunFolderError(f"{path}, line {n}: not a JSON object ({e})") from e
        if not isinstance(r, dict) or not isinstance(r.get("frame"), int) or \
                not isinstance(r.get("world_to_camera"), list) or len(r["world_to_camera"]) != 16:
            raise RunFolderError(f"{path}, line {n}: expected an object with 'frame' and "
                                 "'world_to_camera' (16 numbers)")
        records.append(r)
    return records


def record_pose(r: dict) -> np.ndarray:
    return np.asarray(r["world_to_camera"], dtype=np.float64).reshape(4, 4)


def read_trajectory(path: str) -> list:
    try:
        return [np.asarray(p.camera_to_world) for p in hierslam.read_tum_trajectory(path)]
    except hierslam.Error as e:
        raise RunFolderError(str(e) if path in str(e) else f"{path}: {e}") from e


def read_png(path: str) -> np.ndarray:
    """A PNG as an array (8-bit RGB or 16-bit grey), read by Pillow (a Rerun dependency)."""
    from PIL import Image
    try:
        with Image.open(path) as im:
            im.load()
            return np.asarray(im)
    except (OSError, SyntaxError, ValueError) as e:
        raise RunFolderError(f"{path}: not a readable PNG ({e})") from e


def split_tiles(panel: np.ndarray, count: int, path: str) -> list:
    """The `count` equal-width tiles a panel is made of, left to right."""
    width = panel.shape[1]
    if count <= 0 or width % count:
        raise RunFolderError(f"{path}: {width} pixels wide, not {count} tiles of one width")
    w = width // count
    return [panel[:, i * w:(i + 1) * w] for i in range(count)]


def load_tree(run_dir: str):
    """The class tree the run used, or None without semantics: run.json's "tree" (hierslam_run
    writes it as the run starts), else metrics.json's (written at the end, also by run_slam)."""
    for name, mode_key in (("run.json", "semantic"), ("metrics.json", "semantic_mode")):
        source = os.path.join(run_dir, name)
        if not os.path.isfile(source):
            continue
        info = read_json(source)
        if not isinstance(info, dict):
            raise RunFolderError(f"{source}: expected a JSON object")
        if info.get(mode_key, "none") == "none" or not info.get("tree"):
            return None
        path = info["tree"]
        if not os.path.isfile(path):
            raise RunFolderError(f"{source}: the run's class tree {path} does not exist (needed to name "
                                 "the semantic classes and nodes)")
        try:
            return hierslam.Tree.load(path)
        except hierslam.Error as e:
            raise RunFolderError(f"{path}: {e}") from e
    return None


def log_run_folder(run_dir: str, logger: Logger, *, say: Callable[[str], None] = _say) -> int:
    """Logs the whole run in `run_dir` through `logger`; returns the frames logged."""
    log_run_setup(run_dir, logger, say=say)
    done = log_run_frames(run_dir, logger, say=say)
    log_run_results(run_dir, logger, say=say)
    return done


def _check_folder(run_dir: str) -> None:
    if not os.path.isdir(run_dir):
        raise RunFolderError(f"{run_dir}: no such folder")


def log_run_setup(run_dir: str, logger: Logger, *, say: Callable[[str], None] = _say) -> None:
    """What does not change over the run: the camera, the class tree, the ground-truth path."""
    _check_folder(run_dir)
    path = lambda name: os.path.join(run_dir, name)  # noqa: E731
    tree = load_tree(run_dir)
    intrinsics = read_camera(path("camera.json")) if os.path.isfile(path("camera.json")) else None
    if intrinsics is None:
        say(f"{path('camera.json')} is missing (a run from before it was written): no camera frustum")
    gt = read_trajectory(path("traj_gt.txt")) if os.path.isfile(path("traj_gt.txt")) else None
    logger.log_setup(intrinsics, tree=tree, ground_truth=gt)


def log_run_frames(run_dir: str, logger: Logger, *, start_frame: int = 0, say: Callable[[str], None] = _say,
                   trajectory_fallback: bool = True) -> int:
    """The frames from `start_frame` on: from frames.jsonl (pose and statistics), else from
    traj_est.txt (poses only; not with trajectory_fallback=False). Returns the frames logged."""
    _check_folder(run_dir)
    frames_file = os.path.join(run_dir, "frames.jsonl")
    if os.path.isfile(frames_file):
        frames = [r for r in read_frame_records(frames_file) if r["frame"] >= start_frame]
        for r in frames:
            logger.log_frame(r["frame"], record_pose(r), report=r, seconds=r.get("seconds"),
                             gaussians=r.get("gaussians"), keyframes=r.get("keyframes"))
        return len(frames)
    if not trajectory_fallback:
        return 0
    traj = os.path.join(run_dir, "traj_est.txt")
    if not os.path.isfile(traj):
        raise RunFolderError(f"{run_dir}: neither frames.jsonl nor traj_est.txt: not a hierslam_run folder")
    say(f"{frames_file} is missing (a run from before it was written): camera path from traj_est.txt, "
        "no per-frame statistics")
    poses = read_trajectory(traj)[start_frame:]
    for i, c2w in enumerate(poses, start_frame):
        logger.log_frame(i, np.linalg.inv(c2w))
    return len(poses)


def log_run_results(run_dir: str, logger: Logger, *, say: Callable[[str], None] = _say) -> None:
    """What a finished run wrote at the end: map.ply (at the last frame; without it, a stopped
    --live-map run's map_live.ply, at its frame), the render and semantic panels (at their
    frames), metrics.json."""
    _check_folder(run_dir)
    path = lambda name: os.path.join(run_dir, name)  # noqa: E731
    last = 0
    if os.path.isfile(path("frames.jsonl")):
        last = max([r["frame"] for r in read_frame_records(path("frames.jsonl"))] or [0])
    elif os.path.isfile(path("traj_est.txt")):
        last = max(len(read_trajectory(path("traj_est.txt"))) - 1, 0)
    if os.path.isfile(path("map.ply")):
        try:
            gaussian_map = hierslam.load_map_ply(path("map.ply"))
        except hierslam.Error as e:
            raise RunFolderError(str(e) if "map.ply" in str(e) else f"{path('map.ply')}: {e}") from e
        logger.rec.set_time(E.TIMELINE, sequence=last)
        logger.log_map(gaussian_map, keep_for_renders=False)
    elif os.path.isfile(path(LIVE_MAP)):  # a stopped --live-map run: its last snapshot
        say(f"{path('map.ply')} is missing (the run has not finished?): the map of its last snapshot, "
            f"{path(LIVE_MAP)}")
        LiveMap(run_dir, say=say).poll(logger, fallback_frame=last)
    else:
        say(f"{path('map.ply')} is missing (the run has not finished?): no map")
    log_render_panels(path("renders"), logger, say)
    if os.path.isfile(path("metrics.json")):
        metrics = read_json(path("metrics.json"))
        logger.rec.log(E.METRICS, rr.TextDocument("```json\n" + json.dumps(metrics, indent=2) + "\n```",
                                                  media_type=rr.MediaType.MARKDOWN), static=True)
    else:
        say(f"{path('metrics.json')} is missing (the run has not finished?): no metrics")
    logger.flush()


def log_render_panels(renders_dir: str, logger: Logger, say: Callable[[str], None]) -> None:
    """renders/frame%06d.png (input | render | input depth | render depth, from the final map)
    and, with semantics, renders/frame%06d_semantic_ids.png (labels | prediction | each level)."""
    if not os.path.isdir(renders_dir):
        say(f"{renders_dir} is missing: no render panels")
        return
    names = sorted(os.listdir(renders_dir))
    for name in names:
        m = RENDER_PANEL.match(name)
        if not m:
            continue
        p = os.path.join(renders_dir, name)
        tiles = split_tiles(read_png(p), 4, p)
        logger.rec.set_time(E.TIMELINE, sequence=int(m.group(1)))
        for entity, tile in zip((E.INPUT_COLOR, E.RENDER_COLOR, E.INPUT_DEPTH, E.RENDER_DEPTH), tiles):
            logger.rec.log(entity, rr.Image(tile))
    tree = logger.tree
    if tree is not None and not any(SEMANTIC_IDS_PANEL.match(n) for n in names):
        say(f"{renders_dir} has no frame*_semantic_ids.png (a run from before they were written): "
            "no semantic images")
    for name in names:
        m = SEMANTIC_IDS_PANEL.match(name)
        if not m:
            continue
        p = os.path.join(renders_dir, name)
        if tree is None:
            say(f"{p}: the run folder names no class tree (run.json): semantic panels left out")
            return
        panel = read_png(p)
        if panel.dtype != np.uint16 or panel.ndim != 2:
            raise RunFolderError(f"{p}: expected a 16-bit single-channel PNG of ids")
        tiles = split_tiles(panel, 2 + tree.num_levels, p)
        logger.rec.set_time(E.TIMELINE, sequence=int(m.group(1)))
        logger.rec.log(E.LABELS, rr.SegmentationImage(tiles[0]))
        logger.rec.log(E.PREDICTION, rr.SegmentationImage(tiles[1]))
        for level, tile in enumerate(tiles[2:]):
            logger.rec.log(E.LEVEL.format(level), rr.SegmentationImage(tile))


def snapshot_frame(path: str) -> Optional[int]:
    """The frame a map_live.ply follows: its header's "comment frame N" (None without one)."""
    with open(path, "rb") as f:
        head = f.read(65536)
    header = head.split(b"end_header", 1)[0]
    m = LIVE_MAP_FRAME.search(header)
    return int(m.group(1)) if m else None


class LiveMap:
    """A running hierslam_run --live-map's snapshot, map_live.ply: poll() logs the map each
    time the run has replaced the file (a new mtime, size or inode) since the last poll, on the
    frame timeline at the frame its header names. A file older than `since` (an earlier run's)
    is left out; a missing one is nothing yet; an unreadable one is said, naming it, and skipped."""

    def __init__(self, run_dir: str, *, since: float = 0.0, say: Callable[[str], None] = _say):
        self.path = os.path.join(run_dir, LIVE_MAP)
        self.since = since
        self.say = say
        self._seen = None

    def poll(self, logger: Logger, fallback_frame: int = 0) -> bool:
        """Logs the snapshot if it changed; True when it logged one."""
        try:
            st = os.stat(self.path)
        except FileNotFoundError:
            return False
        key = (st.st_mtime_ns, st.st_size, st.st_ino)
        if key == self._seen or st.st_mtime < self.since:
            return False
        self._seen = key
        try:
            frame = snapshot_frame(self.path)
            gaussian_map = hierslam.load_map_ply(self.path)
        except (OSError, hierslam.Error) as e:
            if os.path.exists(self.path):  # gone meanwhile: the run finished, map.ply has it
                why = str(e) if self.path in str(e) else f"{self.path}: {e}"
                self.say(f"{why}: map snapshot skipped")
            return False
        logger.rec.set_time(E.TIMELINE, sequence=fallback_frame if frame is None else frame)
        logger.log_map(gaussian_map, keep_for_renders=False)
        return True
