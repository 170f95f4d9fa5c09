"""hierslam-view: a hierslam_run folder in the Rerun viewer, after the fact or while it runs.

    hierslam-view RUN_DIR [--save PATH.rrd | --serve | --spawn] [--points N]
    hierslam-view --live [--save PATH.rrd | --serve | --spawn] -- hierslam_run --out DIR ...

--live starts the command, with --live-map added, and follows its run folder (--out, or
--resume's folder): the camera, its path and the per-frame statistics as each frame completes
(frames.jsonl), the map after each mapping step (map_live.ply), then, once the run has finished,
its final map, render panels and semantics.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from typing import List, Optional

from .logger import Logger
from .map_points import DEFAULT_POINT_BUDGET
from .recording import open_recording
from .run_folder import (LiveMap, RunFolderError, log_run_folder, log_run_frames, log_run_results,
                         log_run_setup)

POLL_SECONDS = 0.5


def parse_args(argv: Optional[List[str]]):
    argv = list(sys.argv[1:] if argv is None else argv)
    command: List[str] = []
    if "--" in argv:
        cut = argv.index("--")
        argv, command = argv[:cut], argv[cut + 1:]
    p = argparse.ArgumentParser(prog="hierslam-view", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="\n\n".join(__doc__.split("\n\n")[1:]))
    p.add_argument("run_dir", nargs="?", help="a hierslam_run output folder")
    sink = p.add_mutually_exclusive_group()
    sink.add_argument("--save", metavar="PATH.rrd", help="write a recording file (open it with `rerun PATH.rrd`)")
    sink.add_argument("--serve", action="store_true",
                      help="serve the web viewer on 127.0.0.1 (until Ctrl-C)")
    sink.add_argument("--spawn", action="store_true", help="the native viewer (the default)")
    p.add_argument("--web-port", type=int, default=None, help="--serve: the web viewer's port (default: a free one)")
    p.add_argument("--points", type=int, default=DEFAULT_POINT_BUDGET,
                   help=f"at most this many map points (default {DEFAULT_POINT_BUDGET})")
    p.add_argument("--live", action="store_true", help="run the command after -- and follow its run folder")
    args = p.parse_args(argv)
    if args.points <= 0:
        p.error("--points must be positive")
    if args.live:
        if args.run_dir or not command:
            p.error("--live takes no RUN_DIR, and a command after --: hierslam-view --live -- hierslam_run --out DIR ...")
        args.run_dir = out_dir_of(command)
        if args.run_dir is None:
            p.error("--live: the command must name its run folder (--out DIR or --resume DIR), so that it can be followed")
    elif command:
        p.error("a command after -- needs --live")
    elif not args.run_dir:
        p.error("give a RUN_DIR, or --live -- hierslam_run ...")
    args.command = command
    return args


def out_dir_of(command: List[str]) -> Optional[str]:
    """The run folder a hierslam_run command line writes: --out DIR, else --resume DIR."""
    for flag in ("--out", "--resume"):
        for i, a in enumerate(command):
            if a == flag and i + 1 < len(command):
                return command[i + 1]
            if a.startswith(flag + "="):
                return a[len(flag) + 1:]
    return None


def with_live_map(command: List[str]) -> List[str]:
    """The command with hierslam_run's --live-map (the map after each mapping step) added, unless
    it has it."""
    return command if "--live-map" in command else command + ["--live-map"]


def viewer_of(args) -> str:
    if args.save:
        return "save:" + args.save
    return "serve" if args.serve else "spawn"


def follow(command: List[str], run_dir: str, logger: Logger) -> int:
    """Runs `command`, logging its frames as frames.jsonl grows and its map each time
    map_live.ply is replaced; returns its exit code."""
    started = time.time()
    try:
        proc = subprocess.Popen(command)
    except OSError as e:
        raise RunFolderError(f"cannot run {command[0]}: {e.strerror}") from e
    camera_file = os.path.join(run_dir, "camera.json")
    live_map = LiveMap(run_dir, since=started - 1)
    logged = 0
    set_up = False
    try:
        while True:
            running = proc.poll() is None
            # camera.json is written as the run starts, just before frames.jsonl: one older than
            # this command belongs to an earlier run in the same folder.
            if not set_up and os.path.isfile(camera_file) and os.path.getmtime(camera_file) >= started - 1:
                log_run_setup(run_dir, logger)
                set_up = True
            if set_up:
                logged += log_run_frames(run_dir, logger, start_frame=logged, trajectory_fallback=False)
                live_map.poll(logger, fallback_frame=max(logged - 1, 0))
            if not running:
                break
            time.sleep(POLL_SECONDS)
    except KeyboardInterrupt:
        proc.wait()  # the run got the same Ctrl-C and writes its checkpoint
    if set_up and proc.returncode == 0:
        log_run_results(run_dir, logger)
    return proc.returncode


def main(argv: Optional[List[str]] = None) -> int:
    args = parse_args(argv)
    try:
        logger = Logger(open_recording(viewer_of(args), name=os.path.basename(os.path.normpath(args.run_dir)),
                                       web_port=args.web_port), point_budget=args.points)
        if args.live:
            rc = follow(with_live_map(args.command), args.run_dir, logger)
            if rc != 0:
                print(f"[hierslam-view] the run exited with code {rc}: its frames and map snapshots so far "
                      "are logged, not its final map", file=sys.stderr)
        else:
            rc = 0
            log_run_folder(args.run_dir, logger)
    except RunFolderError as e:
        print(f"hierslam-view: {e}", file=sys.stderr)
        return 2
    logger.flush()
    if args.serve:
        print("[hierslam-view] serving; Ctrl-C stops", file=sys.stderr)
        try:
            while True:
                time.sleep(3600)
        except KeyboardInterrupt:
            pass
    return rc


if __name__ == "__main__":
    sys.exit(main())
