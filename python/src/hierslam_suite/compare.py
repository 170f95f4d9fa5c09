"""`hierslam-suite compare A B`: the differences B - A of two suites' results, with their sign.

Runs are matched on their parameters. A parameter that has one value in each suite (say config
"gn" in A and "adam" in B: what the two suites compare) is left out of the match, except the
dataset and the sequence; the others (sequence, semantic mode, ...) must agree. Cells are B - A with an explicit sign; each
heading says which direction is better.
"""
from __future__ import annotations

import csv
import math
import os
from typing import Dict, List, Optional, Tuple

from .results import TABLE_METRICS
from .runs import PARAMETERS
from .schema import SuiteError


def read_results(path: str) -> Tuple[str, List[Dict[str, str]]]:
    """(results.csv path, rows) of a suite folder or a results.csv; SuiteError naming the file."""
    csv_path = os.path.join(path, "results.csv") if os.path.isdir(path) else path
    try:
        with open(csv_path, newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        raise SuiteError(f"{csv_path}: cannot read ({e.strerror}); is {path} a suite folder?") from None
    except csv.Error as e:
        raise SuiteError(f"{csv_path}: not a results.csv ({e})") from None
    missing = [c for c in ("name", "state", *PARAMETERS) if rows and c not in rows[0]]
    if not rows:
        raise SuiteError(f"{csv_path}: no runs")
    if missing:
        raise SuiteError(f"{csv_path}: not a hierslam-suite results.csv (no column '{missing[0]}')")
    return csv_path, rows


def _number(text: Optional[str]) -> Optional[float]:
    try:
        v = float(text) if text not in (None, "") else None
    except ValueError:
        return None
    return v if v is not None and math.isfinite(v) else None


def compare(path_a: str, path_b: str) -> List[str]:
    csv_a, rows_a = read_results(path_a)
    csv_b, rows_b = read_results(path_b)
    values = {p: ({r[p] for r in rows_a}, {r[p] for r in rows_b}) for p in PARAMETERS}
    # Sequences (and datasets) are always matched: they are the rows.
    fixed = [p for p in PARAMETERS if p not in ("dataset", "sequence")
             and len(values[p][0]) == 1 and len(values[p][1]) == 1]
    match = [p for p in PARAMETERS if p not in fixed]
    lines = [f"A: {csv_a}", f"B: {csv_b}"]
    differing = [p for p in fixed if values[p][0] != values[p][1]]
    for p in differing:
        lines.append(f"  {p}: A {next(iter(values[p][0])) or '-'}, B {next(iter(values[p][1])) or '-'}")

    def key(r):
        return tuple(r[p] for p in match)

    a = {key(r): r for r in rows_a if r["state"] == "done"}
    b = {key(r): r for r in rows_b if r["state"] == "done"}
    common = [k for k in dict.fromkeys(key(r) for r in rows_a) if k in a and k in b]
    only_a = sorted(set(key(r) for r in rows_a) - set(b))
    only_b = sorted(set(key(r) for r in rows_b) - set(a))
    lines.append(f"matched on {', '.join(match) if match else '(nothing: one run each)'}: {len(common)} runs done in both"
                 f"; {len(only_a)} only in A or not done in B, {len(only_b)} only in B or not done in A")
    if not common:
        lines.append("nothing to compare")
        return lines
    # Tables by the matched parameters other than the sequence (and the seed, which is a row too).
    group_params = [p for p in match if p not in ("sequence", "seed")]
    row_params = [p for p in match if p in ("sequence", "seed")]
    groups: Dict[tuple, List[tuple]] = {}
    for k in common:
        g = tuple(v for p, v in zip(match, k) if p in group_params)
        groups.setdefault(g, []).append(k)
    headings = [h for _, h, _, _ in TABLE_METRICS]
    lines.append("lower is better: " + ", ".join(h for _, h, _, low in TABLE_METRICS if low)
                 + "; higher is better: " + ", ".join(h for _, h, _, low in TABLE_METRICS if not low))
    for g, keys in groups.items():
        if group_params:
            lines.append("")
            lines.append(", ".join(f"{p} {v or '-'}" for p, v in zip(group_params, g)))
        widths = [max(8, len(h)) for h in headings]
        label_width = max([len("average")] + [len(_label(match, k, row_params)) for k in keys])
        lines.append("  " + "B - A".ljust(label_width) + "  " + "  ".join(h.rjust(w) for h, w in zip(headings, widths)))
        diffs: Dict[str, List[float]] = {m: [] for m, *_ in TABLE_METRICS}
        for k in keys:
            cells = []
            for (m, _, d, _), w in zip(TABLE_METRICS, widths):
                va, vb = _number(a[k].get(m)), _number(b[k].get(m))
                if va is None or vb is None:
                    cells.append("-".rjust(w))
                    continue
                diffs[m].append(vb - va)
                cells.append(f"{vb - va:+.{d}f}".rjust(w))
            lines.append("  " + _label(match, k, row_params).ljust(label_width) + "  " + "  ".join(cells))
        cells = []
        for (m, _, d, _), w in zip(TABLE_METRICS, widths):
            v = diffs[m]
            cells.append((f"{sum(v) / len(v):+.{d}f}" if v else "-").rjust(w))
        lines.append("  " + "average".ljust(label_width) + "  " + "  ".join(cells))
    return lines


def _label(match: List[str], k: tuple, row_params: List[str]) -> str:
    parts = []
    for p, v in zip(match, k):
        if p == "sequence":
            parts.append(v)
        elif p == "seed":
            parts.append(f"seed {v}" if v else "seed -")
    return " ".join(parts) or "run"
