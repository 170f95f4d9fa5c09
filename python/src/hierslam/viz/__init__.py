"""hierslam.viz: a SLAM run in the Rerun viewer, live or after the fact (an optional extra:
``pip install "./python[viewer]"``; nothing else in hierslam needs Rerun).

    import hierslam
    hierslam.run_slam(ds, config, "runs/x", viewer="spawn")      # or "serve", "save:run.rrd"

    logger = hierslam.viz.Logger.open("save:run.rrd")              # the streaming API
    logger.log_setup(ds.intrinsics)
    for frame in ds:
        report = slam.step(frame)
        logger.log_step(slam, frame, report)

    hierslam-view RUN_DIR --save run.rrd                           # a finished run folder

The entities of a recording are listed in docs/python.md ("Viewer"). The Rerun SDK's own
usage analytics follow the machine's setting: ``rerun analytics disable`` turns them off.
"""
from __future__ import annotations

try:
    import rerun as _rerun  # noqa: F401
except ImportError as _e:  # pragma: no cover - the message is the point
    raise ImportError(
        "hierslam.viz needs the Rerun SDK, an optional extra: pip install \"./python[viewer]\" "
        f"(or pip install rerun-sdk) ({_e})") from _e

from .logger import Logger  # noqa: E402,F401
from .map_points import DEFAULT_POINT_BUDGET, map_points  # noqa: E402,F401
from .recording import open_recording  # noqa: E402,F401
from .run_folder import LiveMap, RunFolderError, log_run_folder  # noqa: E402,F401

__all__ = ["Logger", "DEFAULT_POINT_BUDGET", "LiveMap", "map_points", "open_recording", "RunFolderError",
           "log_run_folder"]
