"""The suite's progress lines (runs done / total, ETA) and its closing summary."""
from __future__ import annotations

import sys
import time
from typing import Any, Dict, List, Optional, TextIO


def fmt_duration(seconds: float) -> str:
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    """One line per finished run: the count over the suite's total, the run, its outcome and
    time, and an ETA from this session's pace (finished runs / elapsed, so parallel runs count)."""

    def __init__(self, total: int, already_done: int, to_run: int, stream: Optional[TextIO] = None):
        self.total, self.done, self.to_run = total, already_done, to_run
        self.finished_now = 0
        self.start = time.monotonic()
        self.stream = stream or sys.stdout
        self.outcomes: Dict[str, int] = {}

    def run_finished(self, name: str, status: Dict[str, Any]) -> None:
        self.finished_now += 1
        state = status.get("state", "?")
        self.outcomes[state] = self.outcomes.get(state, 0) + 1
        if state == "done":
            self.done += 1
        elapsed = time.monotonic() - self.start
        left = self.to_run - self.finished_now
        eta = f"ETA {fmt_duration(elapsed / self.finished_now * left)}" if left else "last"
        seconds = status.get("seconds")
        took = f"{seconds:.1f} s" if isinstance(seconds, (int, float)) else "-"
        line = (f"[suite] {self.done}/{self.total} done  {state:<11} {name}  {took}  "
                f"elapsed {fmt_duration(elapsed)}, {eta}")
        if state != "done" and status.get("error"):
            line += f"\n        {status['error']}"
        print(line, file=self.stream, flush=True)


def summary(states: Dict[str, str], errors: Dict[str, str], run_dirs: Dict[str, str],
            elapsed: float, resume_hint: bool, retry_hint: bool) -> List[str]:
    """The closing lines: counts per state and each run that is not done, with its log."""
    counts: Dict[str, int] = {}
    for s in states.values():
        counts[s] = counts.get(s, 0) + 1
    order = ["done", "failed", "interrupted", "changed", "new"]
    parts = [f"{counts[s]} {s if s != 'new' else 'not run'}" for s in order if counts.get(s)]
    lines = [f"[suite] {len(states)} runs: {', '.join(parts)}  ({fmt_duration(elapsed)})"]
    for name, state in states.items():
        if state in ("failed", "interrupted", "changed"):
            why = errors.get(name) or ""
            lines.append(f"  {state:<11} {name}: {why}")
            lines.append(f"              log: {run_dirs[name]}/log.txt")
    if counts.get("interrupted") and resume_hint:
        lines.append("[suite] interrupted runs are left as they are: run again with --resume to continue them")
    if counts.get("failed") and retry_hint:
        lines.append("[suite] failed runs are not run again unless --retry-failed")
    return lines
