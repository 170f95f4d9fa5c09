"""A run's folder under the suite folder, and what state it is in.

    <suite out>/runs/<run name>/
        status.json   the run's parameters, state, exit status and every attempt
        log.txt       hierslam_run's output, every attempt appended (a header line each)
        config.json   the config given to hierslam_run (the suite's file, its "set", the seed)
        out/          hierslam_run --out: metrics.json, trajectories, map, checkpoints, ...

hierslam_run's own folder is out/ because hierslam_run refuses a non-empty --out it did not
write. States: new (no status.json), done, failed, interrupted (stopped by a signal, or left
"running" by a suite that was killed), changed (the folder holds another setting's run).
"""
from __future__ import annotations

import json
import os
import tempfile
from typing import Any, Dict, Optional, Tuple

STATUS = "status.json"
LOG = "log.txt"
CONFIG = "config.json"
OUT = "out"
# Made by a stopping suite in the folder of each run it handed to Ray: the task, wherever it
# runs, sees it (shared storage) and stops its hierslam_run, or does not start it.
STOP = ".stop"


def request_stop(run_dir: str) -> None:
    try:
        open(os.path.join(run_dir, STOP), "w").close()
    except OSError:
        pass  # the folder does not exist yet: the task has not started


def clear_stop(run_dir: str) -> None:
    try:
        os.unlink(os.path.join(run_dir, STOP))
    except FileNotFoundError:
        pass


def stop_requested(run_dir: str) -> bool:
    return os.path.exists(os.path.join(run_dir, STOP))


def status_path(run_dir: str) -> str:
    return os.path.join(run_dir, STATUS)


def out_dir(run_dir: str) -> str:
    return os.path.join(run_dir, OUT)


def read_status(run_dir: str) -> Tuple[Optional[Dict[str, Any]], Optional[str]]:
    """(status, None), (None, None) when there is none, or (None, error) when it is unreadable."""
    path = status_path(run_dir)
    if not os.path.exists(path):
        return None, None
    try:
        with open(path, encoding="utf-8") as f:
            status = json.load(f)
    except (OSError, json.JSONDecodeError) as e:
        return None, f"{path}: unreadable ({e})"
    if not isinstance(status, dict) or "state" not in status:
        return None, f"{path}: not a run status (no \"state\")"
    return status, None


def write_json_atomic(path: str, value: Any) -> None:
    """Write to a temporary name beside `path` and rename: a reader never sees half a file,
    and a suite killed while writing leaves the previous version."""
    folder = os.path.dirname(path) or "."
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", dir=folder)
    umask = os.umask(0)
    os.umask(umask)
    os.fchmod(fd, 0o666 & ~umask)  # mkstemp's 0600 would hide the file from the cluster's other users
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            json.dump(value, f, indent=2, sort_keys=False)
            f.write("\n")
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def read_metrics(run_dir: str) -> Tuple[Optional[Dict[str, Any]], Optional[str]]:
    """(metrics, None) or (None, the problem naming the file)."""
    path = os.path.join(out_dir(run_dir), "metrics.json")
    if not os.path.exists(path):
        return None, f"{path}: missing"
    try:
        with open(path, encoding="utf-8") as f:
            metrics = json.load(f)
    except (OSError, json.JSONDecodeError) as e:
        return None, f"{path}: corrupt ({e})"
    if not isinstance(metrics, dict):
        return None, f"{path}: corrupt (not a JSON object)"
    return metrics, None


def has_checkpoint(run_dir: str) -> bool:
    out = out_dir(run_dir)
    return (os.path.isfile(os.path.join(out, "run.json"))
            and os.path.isfile(os.path.join(out, "checkpoints", "latest.bin")))


def classify(run_dir: str, fingerprint: str) -> Tuple[str, Optional[str]]:
    """The state of the run in run_dir and, for failed and changed ones, why."""
    status, error = read_status(run_dir)
    if error is not None:
        return "failed", error
    if status is None:
        return "new", None
    if status.get("fingerprint") != fingerprint:
        return "changed", (f"{status_path(run_dir)}: made with other settings (the suite's config, "
                           "paths or flags changed): remove the folder to run it again, or use another --out")
    state = status["state"]
    if state == "done":
        _, problem = read_metrics(run_dir)
        return ("failed", problem) if problem else ("done", None)
    if state == "failed":
        return "failed", status.get("error")
    # "running": the suite that ran it was killed (its hierslam_run got SIGTERM with it).
    return "interrupted", None
