"""Where runs execute: a local pool (concurrent.futures) or Ray tasks on an existing cluster.

Neither schedules anything itself: the pool's threads each wait on one hierslam_run process;
Ray places tasks by their declared resources and retries those whose worker or node was lost
(max_retries). A run that fails (a non-zero exit) is a result, not an exception: it is recorded
in its folder and the other runs go on.
"""
from __future__ import annotations

import os
import re
import signal
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from typing import Any, Callable, Dict, List, Optional

from . import run_folder as rf
from .launch import RunSpec, execute, signal_children, stop_starting
from .schema import Resources, SuiteError

OnDone = Callable[[RunSpec, Dict[str, Any]], None]


class Interrupted(Exception):
    """The suite was stopped (Ctrl-C, SIGTERM); the runs in flight were checkpointed."""


def available_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def split_threads(jobs: int, threads: Optional[int], cores: int) -> int:
    """OpenMP threads per run so that jobs x threads <= cores (at least 1)."""
    if jobs < 1:
        raise SuiteError(f"--jobs must be at least 1, got {jobs}")
    if threads is None:
        if jobs > cores:
            raise SuiteError(f"--jobs {jobs} is more than the {cores} cores here (one thread each at least)")
        return max(1, cores // jobs)
    if threads < 1:
        raise SuiteError(f"--threads must be at least 1, got {threads}")
    if jobs * threads > cores:
        raise SuiteError(f"--jobs {jobs} x --threads {threads} = {jobs * threads} is more than the {cores} cores here")
    return threads


class _StopRequest:
    """SIGTERM to the suite becomes the same stop as Ctrl-C (KeyboardInterrupt in the main thread)."""

    def __enter__(self):
        self.previous = signal.getsignal(signal.SIGTERM)

        def on_term(signum, frame):
            raise KeyboardInterrupt

        try:
            signal.signal(signal.SIGTERM, on_term)
        except ValueError:  # not the main thread: leave SIGTERM alone
            self.previous = None
        return self

    def __exit__(self, *exc):
        if self.previous is not None:
            signal.signal(signal.SIGTERM, self.previous)
        return False


class LocalEngine:
    """`jobs` runs at a time on this machine, each hierslam_run with `threads` OpenMP threads."""

    name = "local"

    def __init__(self, jobs: int, threads: int):
        self.jobs, self.threads = jobs, threads

    def describe(self) -> str:
        return f"local pool: {self.jobs} job(s) x {self.threads} thread(s)"

    def run(self, specs: List[RunSpec], on_done: OnDone) -> None:
        for s in specs:
            s.threads = self.threads
        stop_starting(False)
        pool = ThreadPoolExecutor(max_workers=self.jobs, thread_name_prefix="hierslam-suite")
        futures = {pool.submit(execute, s): s for s in specs}
        pending = set(futures)
        try:
            with _StopRequest():
                while pending:
                    done, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
                    for f in done:
                        on_done(futures[f], _result(f, futures[f]))
        except KeyboardInterrupt:
            # Runs not started stay new; those in flight get one SIGINT each, checkpoint and
            # exit 130 (recorded as interrupted). A second Ctrl-C makes them exit at once.
            stop_starting()
            for f in pending:
                f.cancel()
            signal_children(signal.SIGINT)
            try:
                for f in [f for f in pending if not f.cancelled()]:
                    on_done(futures[f], _result(f, futures[f]))
            except KeyboardInterrupt:
                signal_children(signal.SIGINT)
            pool.shutdown(wait=True)
            raise Interrupted() from None
        pool.shutdown(wait=True)


def _result(future, spec: RunSpec) -> Dict[str, Any]:
    try:
        return future.result()
    except Exception as e:  # a bug or an OS error in launching: record it, go on
        return _record_failure(spec, f"the suite could not run it: {type(e).__name__}: {e}")


def _record_failure(spec: RunSpec, error: str) -> Dict[str, Any]:
    status, _ = rf.read_status(spec.run_dir)
    status = status or {"name": spec.name, "parameters": spec.parameters, "fingerprint": spec.fingerprint,
                        "attempts": []}
    status.update(state="failed", error=error, exit_code=status.get("exit_code"))
    try:
        os.makedirs(spec.run_dir, exist_ok=True)
        rf.write_json_atomic(rf.status_path(spec.run_dir), status)
    except OSError:
        pass
    return status


def ray_runtime_env() -> Dict[str, Any]:
    """The job's runtime environment: this package travels with the job (pure Python, a few
    files), so the workers need Ray and hierslam_run but not this distribution installed. A
    caller that starts Ray itself (ray.init before run_suite) passes it, or installs the
    distribution on every node."""
    return {"py_modules": [os.path.dirname(os.path.abspath(__file__))]}


class RayEngine:
    """Each run a Ray task on an existing cluster (ray.init(address)); the suite folder, the data
    and hierslam_run must be at the same paths on every node (shared storage)."""

    name = "ray"

    def __init__(self, resources: Resources, address: Optional[str] = None,
                 cpus: Optional[int] = None, memory_mb: Optional[int] = None,
                 max_retries: Optional[int] = None):
        try:
            import ray  # noqa: F401
        except ImportError:
            raise SuiteError("--engine ray needs Ray: pip install \"./python[ray]\"") from None
        self.address = address
        self.cpus = cpus if cpus is not None else resources.cpus
        self.memory_mb = memory_mb if memory_mb is not None else resources.memory_mb
        self.max_retries = max_retries if max_retries is not None else resources.max_retries

    def describe(self) -> str:
        mem = f", {self.memory_mb} MB" if self.memory_mb else ""
        return f"Ray tasks: {self.cpus} CPU(s){mem} each, max_retries {self.max_retries}"

    def run(self, specs: List[RunSpec], on_done: OnDone) -> None:
        import ray

        if not ray.is_initialized():
            try:
                ray.init(address=self.address, log_to_driver=False, runtime_env=ray_runtime_env())
            except Exception as e:  # ConnectionError and Ray's own: one line, not a traceback
                where = self.address or "Ray's default (RAY_ADDRESS, a local cluster, or a new one)"
                raise SuiteError(f"cannot connect to the Ray cluster at {where}: {e}") from None
        options: Dict[str, Any] = {"num_cpus": self.cpus, "max_retries": self.max_retries,
                                   "retry_exceptions": False}
        if self.memory_mb:
            options["memory"] = self.memory_mb * 1024 * 1024
        task = ray.remote(execute)
        refs = {}
        for s in specs:
            rf.clear_stop(s.run_dir)
            s.threads = self.cpus
            refs[task.options(name=f"hierslam-suite:{s.name}", **options).remote(s)] = s
        pending = list(refs)
        try:
            with _StopRequest():
                while pending:
                    done, pending = ray.wait(pending, num_returns=1, timeout=0.5)
                    for ref in done:
                        on_done(refs[ref], self._get(ray, ref, refs[ref]))
        except KeyboardInterrupt:
            # A running task sees its run folder's stop file (on the shared storage) and passes
            # one SIGINT to its hierslam_run (launch._wait), which checkpoints; queued tasks are
            # cancelled, and one that starts anyway sees the file and does nothing.
            for ref in pending:
                rf.request_stop(refs[ref].run_dir)
            for ref in pending:
                ray.cancel(ref)
            for ref in pending:
                status = self._get(ray, ref, refs[ref])
                if status.get("state") != "new":
                    on_done(refs[ref], status)
            raise Interrupted() from None

    @staticmethod
    def _get(ray, ref, spec: RunSpec) -> Dict[str, Any]:
        try:
            return ray.get(ref)
        except ray.exceptions.TaskCancelledError:
            status, _ = rf.read_status(spec.run_dir)
            if status is None:
                return {"name": spec.name, "state": "new", "error": "cancelled before it started"}
            if status.get("state") == "running":
                status.update(state="interrupted", error="cancelled")
            return status
        except ray.exceptions.RayError as e:  # retries exhausted: a lost worker or node, an OOM kill
            text = re.sub(r"\x1b\[[0-9;]*m", "", str(e)).strip().splitlines()
            last = next((ln.strip() for ln in reversed(text) if ln.strip()), type(e).__name__)
            return _record_failure(spec, f"the Ray task failed ({type(e).__name__}): {last}")

