"""A plot per table metric across the sequences: grouped bars, one per config and semantic
mode (the mean over seeds), plots/<metric>.png. matplotlib is the optional extra `plot`; without
it the plots are skipped, and the suite says so."""
from __future__ import annotations

import os
from typing import Any, Dict, List

from .results import TABLE_METRICS, group_key, group_title, table_cells


def write_plots(folder: str, records: List[Dict[str, Any]]) -> str:
    """Write the plots; returns the line to print (where they went, or why there are none)."""
    try:
        import matplotlib

        matplotlib.use("Agg")  # files only: no display needed
        import matplotlib.pyplot as plt
    except ImportError:
        return '[suite] plots skipped: matplotlib is not installed (pip install "./python[plot]")'
    groups: Dict[tuple, List[Dict[str, Any]]] = {}
    for r in records:
        groups.setdefault(group_key(r), []).append(r)
    sequences: List[str] = []
    for r in records:
        if r["sequence"] not in sequences:
            sequences.append(r["sequence"])
    os.makedirs(folder, exist_ok=True)
    written = 0
    for key, heading, _, lower_better in TABLE_METRICS:
        series = []
        for gkey, recs in groups.items():
            seqs, means, _ = table_cells(recs)
            ys = [means[s][key] if s in means else None for s in sequences]
            if any(y is not None for y in ys):
                series.append((group_title(gkey), ys))
        path = os.path.join(folder, f"{key}.png")
        if not series:
            if os.path.exists(path):
                os.unlink(path)  # no longer any value: an old plot would mislead
            continue
        fig, ax = plt.subplots(figsize=(max(5.0, 0.9 * len(sequences) + 3), 4))
        xs = list(range(len(sequences)))
        width = 0.8 / len(series)  # grouped bars: sequences are categories, not a line
        for i, (title, ys) in enumerate(series):
            pts = [(x + (i - (len(series) - 1) / 2) * width, y) for x, y in zip(xs, ys) if y is not None]
            ax.bar([p[0] for p in pts], [p[1] for p in pts], width=width, label=title)
        ax.set_xticks(xs)
        ax.set_xticklabels(sequences, rotation=30, ha="right")
        ax.set_ylabel(heading + (" (lower is better)" if lower_better else " (higher is better)"))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=1, frameon=False)
        fig.savefig(path + ".tmp.png", dpi=110, bbox_inches="tight")
        plt.close(fig)
        os.replace(path + ".tmp.png", path)
        written += 1
    return f"[suite] plots: {written} in {folder}"
