"""Agreement of a tree with a curated grouping: the adjusted Rand index.

``python -m hierslam_tree.agreement TREE --classes scannetv2-labels.combined.tsv``
prints, for the table's ``nyu40class`` and ``eigen13class`` columns, the tree
level whose number of nodes is nearest to the grouping's number of groups and
the adjusted Rand index (Hubert and Arabie) between the two partitions of the
classes.  Void (id 0) is left out; a class's curated group is its first row's.
"""
from __future__ import annotations

import argparse
import csv
from collections import Counter


def _pairs(n: int) -> float:
    return n * (n - 1) / 2


def adjusted_rand_index(a: list, b: list) -> float:
    """ARI of two labelings of the same items (1 = identical, ~0 = chance)."""
    if len(a) != len(b):
        raise ValueError("labelings differ in length")
    n = len(a)
    if n < 2:
        return 1.0
    index = sum(_pairs(c) for c in Counter(zip(a, b)).values())
    sa = sum(_pairs(c) for c in Counter(a).values())
    sb = sum(_pairs(c) for c in Counter(b).values())
    expected = sa * sb / _pairs(n)
    top = (sa + sb) / 2
    if top == expected:
        return 1.0
    return (index - expected) / (top - expected)


def level_partition(doc: dict, level: int) -> dict[int, int]:
    """Class id -> id of the class leaf's ancestor at ``level``."""
    nodes = doc["nodes"]
    out = {}
    for c in doc["classes"]:
        n = nodes[c["leaf"]]
        while n["level"] > level:
            n = nodes[n["parent"]]
        out[c["id"]] = n["id"]
    return out


def level_sizes(doc: dict) -> list[int]:
    sizes = [0] * len(doc["levels"])
    for n in doc["nodes"]:
        sizes[n["level"]] += 1
    return sizes


def curated(table: str, column: str) -> dict[int, str]:
    """Class id -> its group in ``column`` of a ScanNet-style table (first row wins)."""
    with open(table, encoding="utf-8") as f:
        rows = list(csv.DictReader(f, delimiter="\t"))
    out: dict[int, str] = {}
    for r in rows:
        out.setdefault(int(r["id"]), r[column])
    return out


def agreement(doc: dict, groups: dict[int, str]) -> tuple[int, int, float]:
    """(level, its node count, ARI) for the level nearest in size to ``groups``."""
    k = len(set(groups.values()))
    sizes = level_sizes(doc)
    level = min(range(len(sizes)), key=lambda l: (abs(sizes[l] - k), l))
    part = level_partition(doc, level)
    ids = sorted(i for i in groups if i in part and i != 0)
    return level, sizes[level], adjusted_rand_index([part[i] for i in ids],
                                                    [groups[i] for i in ids])


def main(argv=None) -> int:
    import json
    p = argparse.ArgumentParser(prog="python -m hierslam_tree.agreement", description=__doc__)
    p.add_argument("tree")
    p.add_argument("--classes", required=True, help="scannetv2-labels.combined.tsv")
    p.add_argument("--columns", default="nyu40class,eigen13class")
    a = p.parse_args(argv)
    with open(a.tree, encoding="utf-8") as f:
        doc = json.load(f)
    for col in a.columns.split(","):
        groups = curated(a.classes, col)
        level, size, ari = agreement(doc, groups)
        print(f"{col}: {len(set(groups.values()))} groups; tree level {level} "
              f"({size} nodes); ARI {ari:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
