"""The suite's results: results.csv (one row per run, every metrics.json key) and results.md
(tables in the papers' layout: a row per sequence and the average, grouped by config and
semantic mode), written from the run folders, whatever state the runs are in."""
from __future__ import annotations

import csv
import json
import math
import os
from typing import Any, Dict, List, Optional, Sequence, TextIO, Tuple

from . import run_folder as rf
from .runs import PARAMETERS, Run

# The table's columns: (metrics.json key, heading, decimals, lower is better).
TABLE_METRICS: List[Tuple[str, str, int, bool]] = [
    ("ate_rmse_cm", "ATE RMSE [cm]", 2, True),
    ("ate_mean_cm", "ATE mean [cm]", 2, True),
    ("psnr_db", "PSNR [dB]", 2, False),
    ("ssim", "SSIM", 3, False),
    ("depth_l1_cm", "depth L1 [cm]", 2, True),
    ("miou_pct", "mIoU [%]", 2, False),
    ("seconds_per_frame", "s/frame", 3, True),
]
STATUS_COLUMNS = ["name", *PARAMETERS, "state", "exit_code", "seconds", "error"]
# Parameters that group tables (sequence and seed are the rows and the average over seeds).
GROUP_PARAMETERS = ("dataset", "config", "semantic", "tree", "backend")


def collect(out: str, runs: Sequence[Run]) -> List[Dict[str, Any]]:
    """A record per run: its parameters, its state and, when done, its metrics."""
    records = []
    for run in runs:
        run_dir = os.path.join(out, "runs", run.name)
        status, error = rf.read_status(run_dir)
        record: Dict[str, Any] = {"name": run.name, **run.parameters(), "state": "new",
                                  "exit_code": None, "seconds": None, "error": error, "metrics": {}}
        if status is not None:
            record.update(state=status.get("state"), exit_code=status.get("exit_code"),
                          seconds=status.get("seconds"), error=status.get("error"))
            if record["state"] == "running":
                record["state"] = "interrupted"
        if record["state"] == "done":
            metrics, problem = rf.read_metrics(run_dir)
            if problem:
                record.update(state="failed", error=problem)
            else:
                record["metrics"] = metrics
        elif error:
            record["state"] = "failed"
        records.append(record)
    return records


def write_csv(path: str, records: List[Dict[str, Any]]) -> None:
    keys = sorted({k for r in records for k in r["metrics"]})
    # metrics.json's "backend" and "tree" (what the run used: auto resolved, the tree's path)
    # beside the parameters of the same names.
    headings = [f"metrics.{k}" if k in STATUS_COLUMNS else k for k in keys]
    with open(path + ".tmp", "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(STATUS_COLUMNS + headings)
        for r in records:
            row = [_cell(r.get(c)) for c in STATUS_COLUMNS]
            row += [_cell(r["metrics"].get(k)) for k in keys]
            w.writerow(row)
    os.replace(path + ".tmp", path)


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, (list, dict)):
        return json.dumps(value)  # e.g. miou_levels_pct: one cell, JSON
    if isinstance(value, float):
        return repr(value)
    return str(value)


def group_key(record: Dict[str, Any]) -> Tuple:
    return tuple(record[p] for p in GROUP_PARAMETERS)


def group_title(key: Tuple) -> str:
    dataset, config, semantic, tree, backend = key
    mode = semantic if tree is None else f"{semantic} (tree {tree})"
    return f"{dataset}: config {config}, semantic {mode}, backend {backend}"


def table_cells(records: List[Dict[str, Any]]) -> Tuple[List[str], Dict[str, Dict[str, Optional[float]]], Dict[str, Tuple[int, int]]]:
    """For one group: the sequences in order, sequence -> metric -> the mean over its finished
    seeds (None when none has it), and sequence -> (runs done, runs)."""
    sequences: List[str] = []
    values: Dict[str, Dict[str, List[float]]] = {}
    counts: Dict[str, Tuple[int, int]] = {}
    for r in records:
        seq = r["sequence"]
        if seq not in values:
            sequences.append(seq)
            values[seq] = {k: [] for k, *_ in TABLE_METRICS}
            counts[seq] = (0, 0)
        done, total = counts[seq]
        counts[seq] = (done + (r["state"] == "done"), total + 1)
        for k, *_ in TABLE_METRICS:
            v = r["metrics"].get(k)
            if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v):
                values[seq][k].append(float(v))
    means = {s: {k: (sum(v) / len(v) if v else None) for k, v in m.items()} for s, m in values.items()}
    return sequences, means, counts


def averages(sequences: List[str], means: Dict[str, Dict[str, Optional[float]]]) -> Dict[str, Tuple[Optional[float], int]]:
    """metric -> (the mean over the sequences that have it, how many have it)."""
    out = {}
    for k, *_ in TABLE_METRICS:
        vals = [means[s][k] for s in sequences if means[s][k] is not None]
        out[k] = (sum(vals) / len(vals) if vals else None, len(vals))
    return out


def markdown(suite_name: str, records: List[Dict[str, Any]]) -> str:
    groups: Dict[Tuple, List[Dict[str, Any]]] = {}
    for r in records:
        groups.setdefault(group_key(r), []).append(r)
    seeds = sorted({r["seed"] for r in records if r["seed"] is not None})
    lines = [f"# Suite {suite_name}", ""]
    n_done = sum(r["state"] == "done" for r in records)
    lines.append(f"{len(records)} runs, {n_done} done. Each cell is a sequence's value"
                 + (f", the mean over its seeds ({', '.join(map(str, seeds))})" if len(seeds) > 1 else "")
                 + "; \"average\" is the mean over the sequences (a count in brackets when some lack the value);"
                 " \"-\" no value (a run not done, or a metric the mode does not have).")
    header = "| sequence | " + " | ".join(h for _, h, _, _ in TABLE_METRICS) + " | runs done |"
    rule = "|---|" + "---:|" * len(TABLE_METRICS) + "---:|"
    for key, recs in groups.items():
        sequences, means, counts = table_cells(recs)
        lines += ["", f"## {group_title(key)}", "", header, rule]
        for s in sequences:
            cells = [_fmt(means[s][k], d) for k, _, d, _ in TABLE_METRICS]
            done, total = counts[s]
            lines.append(f"| {s} | " + " | ".join(cells) + f" | {done}/{total} |")
        avg = averages(sequences, means)
        cells = []
        for k, _, d, _ in TABLE_METRICS:
            v, n = avg[k]
            cells.append(_fmt(v, d) + (f" ({n}/{len(sequences)})" if v is not None and n < len(sequences) else ""))
        done = sum(c[0] for c in counts.values())
        total = sum(c[1] for c in counts.values())
        lines.append("| **average** | " + " | ".join(cells) + f" | {done}/{total} |")
    not_done = [r for r in records if r["state"] != "done"]
    if not_done:
        lines += ["", "## Runs not done", "", "| run | state | why |", "|---|---|---|"]
        for r in not_done:
            why = (r.get("error") or "").replace("|", "\\|")
            lines.append(f"| {r['name']} | {r['state']} | {why} |")
    return "\n".join(lines) + "\n"


def _fmt(v: Optional[float], decimals: int) -> str:
    return "-" if v is None else f"{v:.{decimals}f}"


def write_results(out: str, suite_name: str, runs: Sequence[Run], stream: Optional[TextIO] = None) -> List[str]:
    """Write results.csv, results.md and the plots; returns the lines to print."""
    from .plots import write_plots

    records = collect(out, runs)
    csv_path = os.path.join(out, "results.csv")
    md_path = os.path.join(out, "results.md")
    write_csv(csv_path, records)
    text = markdown(suite_name, records)
    with open(md_path + ".tmp", "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(md_path + ".tmp", md_path)
    lines = [f"[suite] results: {csv_path}, {md_path}"]
    lines.append(write_plots(os.path.join(out, "plots"), records))
    return lines
