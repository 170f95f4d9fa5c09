"""Running a suite: decide what each run needs (skip, start, continue, retry), hand those to an
engine, then write the results. The suite folder:

    <out>/suite.json      the suite file as given (a copy, for the record)
    <out>/runs.json       every run of the suite: its name and parameters
    <out>/runs/<name>/    one folder per run (run_folder.py)
    <out>/results.csv, results.md, plots/   (results.py, plots.py)
"""
from __future__ import annotations

import errno
import fcntl
import hashlib
import json
import os
import shutil
import sys
import time
from dataclasses import dataclass
from typing import Dict, List, Optional, TextIO

from . import run_folder as rf
from .engines import Interrupted
from .launch import RunSpec
from .progress import Progress, summary
from .results import write_results
from .runs import expand_runs, resume_command, run_command
from .schema import Suite, SuiteError, merged_config


@dataclass
class SuiteOutcome:
    states: Dict[str, str]        # run name -> done, failed, interrupted, changed, new
    interrupted: bool             # the suite itself was stopped

    @property
    def exit_code(self) -> int:
        if self.interrupted:
            return 130
        return 0 if all(s == "done" for s in self.states.values()) else 1


def default_out(suite: Suite) -> str:
    return suite.out or os.path.abspath(os.path.join("runs", "suites", suite.name))


def plan(suite: Suite, out: str, binary: str) -> List[tuple]:
    """(run, run_dir, spec, state, why) for every run of the suite, in order."""
    rows = []
    for run in expand_runs(suite):
        run_dir = os.path.join(out, "runs", run.name)
        config = merged_config(suite.configs[run.config], run.seed)
        out_dir = rf.out_dir(run_dir)
        cmd = run_command(suite, run, binary, out_dir, os.path.join(run_dir, rf.CONFIG))
        spec = RunSpec(name=run.name, run_dir=run_dir, parameters=run.parameters(),
                       fingerprint=_fingerprint(cmd, config), config=config, command=cmd,
                       resume_command=resume_command(binary, out_dir), action="start", threads=1)
        state, why = rf.classify(run_dir, spec.fingerprint)
        rows.append((run, run_dir, spec, state, why))
    return rows


def _fingerprint(cmd: List[str], config: dict) -> str:
    """What makes a run the same run: its flags and config (not the binary's path, so a suite
    may be continued with another build of the same code)."""
    text = json.dumps({"command": cmd[1:], "config": config}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def run_suite(suite: Suite, engine, binary: str, out: Optional[str] = None, resume: bool = False,
              retry_failed: bool = False, dry_run: bool = False, stream: Optional[TextIO] = None) -> SuiteOutcome:
    stream = stream or sys.stdout
    out = os.path.abspath(out or default_out(suite))
    try:
        os.makedirs(os.path.join(out, "runs"), exist_ok=True)
    except OSError as e:
        raise SuiteError(f"{out}: cannot create the suite folder ({e.strerror})") from None
    with _SuiteLock(out):
        rows = plan(suite, out, binary)
        shutil.copyfile(suite.path, os.path.join(out, "suite.json"))
        rf.write_json_atomic(os.path.join(out, "runs.json"),
                             {"suite": suite.name, "runs": [{"name": r.name, **r.parameters()} for r, *_ in rows]})
        states = {r.name: state for r, _, _, state, _ in rows}
        errors = {r.name: why for r, _, _, _, why in rows if why}
        run_dirs = {r.name: d for r, d, *_ in rows}
        todo: List[RunSpec] = []
        for run, _, spec, state, _ in rows:
            if state == "new":
                todo.append(spec)
            elif state == "interrupted" and resume:
                spec.action = "resume"
                todo.append(spec)
            elif state == "failed" and retry_failed:
                spec.action = "restart"
                todo.append(spec)
        counts = {s: list(states.values()).count(s) for s in ("done", "failed", "interrupted", "changed")}
        print(f"[suite] {suite.name}: {len(rows)} runs in {out}", file=stream)
        print(f"[suite] {counts['done']} done (skipped), {counts['failed']} failed"
              f"{' (run again: --retry-failed)' if retry_failed else ' (skipped; --retry-failed runs them again)'}, "
              f"{counts['interrupted']} interrupted"
              f"{' (continued: --resume)' if resume else ' (skipped; --resume continues them)'}"
              f"{', %d changed (skipped)' % counts['changed'] if counts['changed'] else ''}; "
              f"{len(todo)} to run on {engine.describe()}", file=stream, flush=True)
        if dry_run:
            for run, _, spec, state, _ in rows:
                mark = spec.action if spec in todo else "skip"
                print(f"  {state:<11} {mark:<8} {run.name}", file=stream)
            return SuiteOutcome(states, interrupted=False)

        started = time.monotonic()
        progress = Progress(len(rows), counts["done"], len(todo), stream)

        def on_done(spec: RunSpec, status: dict) -> None:
            states[spec.name] = status.get("state", "failed")
            if status.get("error"):
                errors[spec.name] = status["error"]
            else:
                errors.pop(spec.name, None)
            progress.run_finished(spec.name, status)

        interrupted = False
        if todo:
            try:
                engine.run(todo, on_done)
            except Interrupted:
                interrupted = True
                print("[suite] stopped: runs in flight were checkpointed (--resume continues them); "
                      "writing the results so far", file=stream, flush=True)
        # The states as the folders now have them (a run the engine never reported stays as it was).
        for run, run_dir, spec, _, _ in rows:
            state, why = rf.classify(run_dir, spec.fingerprint)
            states[run.name] = state
            if why:
                errors[run.name] = why
        for line in write_results(out, suite.name, [r for r, *_ in rows], stream=stream):
            print(line, file=stream)
        for line in summary(states, errors, run_dirs, time.monotonic() - started,
                            resume_hint=not resume, retry_hint=not retry_failed):
            print(line, file=stream)
        stream.flush()
        return SuiteOutcome(states, interrupted)


class _SuiteLock:
    """One suite process per suite folder at a time (an advisory lock on <out>/.lock)."""

    def __init__(self, out: str):
        self.path = os.path.join(out, ".lock")

    def __enter__(self):
        self.f = open(self.path, "a+")
        try:
            fcntl.flock(self.f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as e:
            self.f.seek(0)
            holder = self.f.read().strip() or "another process"
            self.f.close()
            if e.errno in (errno.EAGAIN, errno.EACCES):
                raise SuiteError(f"{os.path.dirname(self.path)}: in use by {holder} (one suite process per folder)") from None
            raise
        self.f.seek(0)
        self.f.truncate()
        self.f.write(f"pid {os.getpid()} on {os.uname().nodename}\n")
        self.f.flush()
        return self

    def __exit__(self, *exc):
        fcntl.flock(self.f, fcntl.LOCK_UN)
        self.f.close()
        return False


__all__ = ["run_suite", "plan", "default_out", "SuiteOutcome"]
