"""One run: launch hierslam_run for it, keep its log and exit status in its folder.

This is what a pool thread or a Ray task executes (the standard library only, so that a Ray
worker needs nothing but this package). The engine's work stays in hierslam_run; this only
chooses the command line (a fresh start or --resume), waits, and records the outcome.
"""
from __future__ import annotations

import ctypes
import os
import signal
import socket
import subprocess
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

from . import run_folder as rf

# Exit statuses that mean "stopped, resumable": hierslam_run exits 130 on SIGINT and SIGTERM
# after writing a checkpoint; a child killed by those signals before it installed its handler.
_INTERRUPTED = {130, -signal.SIGINT, -signal.SIGTERM, -signal.SIGHUP}


@dataclass
class RunSpec:
    """Everything a run needs, as plain values (it travels to Ray workers)."""
    name: str
    run_dir: str
    parameters: Dict[str, Any]
    fingerprint: str
    config: Dict[str, Any]            # written to <run_dir>/config.json for a fresh start
    command: List[str]                # the fresh start
    resume_command: List[str]
    action: str                       # "start", "resume" (continue an interrupted run), "restart" (a failed one)
    threads: int                      # OMP_NUM_THREADS of hierslam_run
    env: Dict[str, str] = field(default_factory=dict)


# The hierslam_run processes this interpreter is running, so that the local engine can pass
# a stop on to them (they run in sessions of their own: a Ctrl-C reaches the suite only, and
# the suite sends each child exactly one SIGINT, which makes it checkpoint and exit 130).
_children_lock = threading.Lock()
_children: Dict[int, subprocess.Popen] = {}


_stopping = threading.Event()  # set by the local engine on a stop: no new run starts


def stop_starting(stop: bool = True) -> None:
    """Stop (or, with False, allow again) the starting of runs in this process."""
    if stop:
        _stopping.set()
    else:
        _stopping.clear()


def signal_children(sig: int) -> int:
    """Send `sig` to every hierslam_run this process runs; returns how many."""
    with _children_lock:
        procs = list(_children.values())
    for p in procs:
        try:
            p.send_signal(sig)
        except ProcessLookupError:
            pass
    return len(procs)


def _child_setup() -> None:
    """In the child before exec: SIGTERM when the thread that started it dies (Linux
    PR_SET_PDEATHSIG), so that a suite killed with SIGKILL still leaves its runs checkpointed
    and stopped, not running on unseen."""
    try:
        if _prctl is not None:
            _prctl(1, signal.SIGTERM, 0, 0, 0)  # PR_SET_PDEATHSIG = 1
    except Exception:  # not Linux: nothing to do
        pass
    # A Ray worker runs tasks with signals blocked, and exec keeps the mask: unblocked, or the
    # SIGINT that stops hierslam_run would never arrive.
    signal.pthread_sigmask(signal.SIG_SETMASK, [])


try:  # resolved before any fork: nothing is loaded in the child
    _prctl = ctypes.CDLL(None, use_errno=True).prctl
except (OSError, AttributeError):  # pragma: no cover - not Linux
    _prctl = None


def execute(spec: RunSpec) -> Dict[str, Any]:
    """Run `spec` to its end and return its final status (also written to status.json)."""
    previous, _ = rf.read_status(spec.run_dir)
    if _stopping.is_set() or rf.stop_requested(spec.run_dir):  # the suite is stopping: leave the run as it was
        return previous or {"name": spec.name, "state": "new", "error": None}
    os.makedirs(spec.run_dir, exist_ok=True)
    attempts = list(previous.get("attempts", [])) if previous else []
    action = spec.action
    # A task that Ray runs again after its worker was lost finds its own attempt "running":
    # it continues from that attempt's checkpoint, like --resume.
    if action == "start" and previous and previous.get("state") == "running":
        action = "resume"
    out = rf.out_dir(spec.run_dir)
    if action == "resume" and rf.has_checkpoint(spec.run_dir):
        command = list(spec.resume_command)
    else:
        if action == "resume":
            action = "restart"  # interrupted before its first checkpoint: start over
        rf.write_json_atomic(os.path.join(spec.run_dir, rf.CONFIG), spec.config)
        command = list(spec.command)
        if os.path.isfile(os.path.join(out, "run.json")):
            command.append("--overwrite")  # an earlier attempt's output (hierslam_run clears only those)
    started = time.time()
    attempt = {"action": action, "command": command, "host": socket.gethostname(),
               "threads": spec.threads, "started": _iso(started)}
    attempts.append(attempt)
    status = {"name": spec.name, "parameters": spec.parameters, "fingerprint": spec.fingerprint,
              "state": "running", "exit_code": None, "error": None, "seconds": None,
              "attempts": attempts}
    rf.write_json_atomic(rf.status_path(spec.run_dir), status)

    env = dict(os.environ)
    env.update(spec.env)
    env["OMP_NUM_THREADS"] = str(spec.threads)
    log_path = os.path.join(spec.run_dir, rf.LOG)
    with open(log_path, "ab") as log:
        log.write(f"=== attempt {len(attempts)}: {action} on {attempt['host']} at {attempt['started']}, "
                  f"{spec.threads} thread(s)\n$ {' '.join(command)}\n".encode())
        log.flush()
        log_start = log.tell()
        try:
            if _stopping.is_set():
                raise KeyboardInterrupt  # handled below: recorded as interrupted, nothing started
            proc = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                    env=env, cwd=spec.run_dir, start_new_session=True,
                                    preexec_fn=_child_setup)
        except KeyboardInterrupt:
            return _finish(spec, status, attempt, started, 130, None)
        except OSError as e:
            return _finish(spec, status, attempt, started, None, f"cannot start {command[0]}: {e.strerror}")
        with _children_lock:
            _children[proc.pid] = proc
        attempt["pid"] = proc.pid
        rf.write_json_atomic(rf.status_path(spec.run_dir), status)
        try:
            code = _wait(proc, spec.run_dir)
        finally:
            with _children_lock:
                _children.pop(proc.pid, None)
    return _finish(spec, status, attempt, started, code, None, log_path, log_start)


def _wait(proc: subprocess.Popen, run_dir: str) -> int:
    """Wait for the child. A stop (the suite's stop file in the run folder, or a
    KeyboardInterrupt here) becomes one SIGINT to the child, which checkpoints and exits 130."""
    stop_sent = False
    while True:
        try:
            return proc.wait(timeout=0.25)
        except subprocess.TimeoutExpired:
            if not stop_sent and rf.stop_requested(run_dir):
                stop_sent = True
                try:
                    proc.send_signal(signal.SIGINT)
                except ProcessLookupError:
                    pass
            continue
        except KeyboardInterrupt:
            try:
                proc.send_signal(signal.SIGINT)
            except ProcessLookupError:
                pass


def _finish(spec: RunSpec, status: Dict[str, Any], attempt: Dict[str, Any], started: float,
            code: Optional[int], error: Optional[str], log_path: Optional[str] = None,
            log_start: int = 0) -> Dict[str, Any]:
    seconds = time.time() - started
    attempt.update(finished=_iso(time.time()), seconds=round(seconds, 3), exit_code=code)
    if error is not None:
        state = "failed"
    elif code == 0:
        _, problem = rf.read_metrics(spec.run_dir)
        state, error = ("failed", f"exited 0 but {problem}") if problem else ("done", None)
    elif code in _INTERRUPTED:
        state, error = "interrupted", f"stopped by a signal (exit {code}); --resume continues it"
    else:
        state = "failed"
        reason = f"killed by signal {-code}" if code < 0 else f"exit status {code}"
        last = _last_message(log_path, log_start) if log_path else ""
        error = f"{reason}: {last}" if last else reason
    status.update(state=state, exit_code=code, error=error, seconds=round(seconds, 3))
    rf.write_json_atomic(rf.status_path(spec.run_dir), status)
    return status


def _last_message(log_path: str, start: int) -> str:
    """The attempt's last error line (else its last line), for the summary."""
    try:
        with open(log_path, "rb") as f:
            f.seek(start)
            text = f.read().decode("utf-8", "replace")
    except OSError:
        return ""
    lines = [ln.strip() for chunk in text.splitlines() for ln in chunk.split("\r") if ln.strip()]
    for ln in reversed(lines):
        if "error" in ln.lower():
            return ln[:300]
    return lines[-1][:300] if lines else ""


def _iso(t: float) -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%S", time.localtime(t))
