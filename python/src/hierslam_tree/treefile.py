"""The tree file of docs/formats.md: writing it from built nodes, reading and checking it.

Nodes are numbered breadth first (level by level, siblings in order), so a
node's ``index`` is its position among its siblings and ``levels[l]`` is the
largest number of children of a level-(l-1) node (level 0: the top nodes).
The bytes depend only on the tree: no timestamps, fixed key order.
"""
from __future__ import annotations

import json
from dataclasses import dataclass

from .builder import Node
from .inputs import ClassList
from .names import name_key

FORMAT = "hierslam-tree"
VERSION = 1


class TreeFileError(ValueError):
    """A tree file that cannot be read; the message names the file."""


def tree_document(name: str, source: dict, top: list[Node], classes: ClassList) -> dict:
    """The JSON document for a built tree."""
    nodes, leaf_of = [], {}
    frontier = [(n, None) for n in top]
    level = 0
    levels = [len(top)]
    while frontier:
        nxt = []
        width = 0
        sibling = {}
        for node, parent in frontier:
            idx = sibling.get(parent, 0)
            sibling[parent] = idx + 1
            nid = len(nodes)
            nodes.append({"id": nid, "name": node.name, "level": level, "parent": parent,
                          "index": idx})
            if node.label is not None:
                leaf_of[node.label] = nid
            width = max(width, len(node.children))
            nxt.extend((c, nid) for c in node.children)
        if nxt:
            levels.append(width)
        frontier = nxt
        level += 1
    out_classes = [{"id": c.id, "name": c.name, "leaf": leaf_of[c.label]}
                   for c in classes.classes]
    return {"format": FORMAT, "version": VERSION, "name": name, "source": source,
            "levels": levels, "nodes": nodes, "classes": out_classes}


def dumps(doc: dict) -> str:
    """Canonical text: one node or class a line, ASCII, trailing newline."""
    def j(x):
        return json.dumps(x, ensure_ascii=True)
    head = ", ".join(f"{j(k)}: {j(doc[k])}" for k in
                     ("format", "version", "name", "source", "levels"))
    nodes = ",\n  ".join(j(n) for n in doc["nodes"])
    classes = ",\n  ".join(j(c) for c in doc["classes"])
    return f"{{{head},\n \"nodes\": [\n  {nodes}],\n \"classes\": [\n  {classes}]}}\n"


def load_tree(path: str) -> dict:
    """Read a tree file (structure is checked by ``check_tree``)."""
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except OSError as e:
        raise TreeFileError(f"{path}: cannot read: {e}") from e
    except json.JSONDecodeError as e:
        raise TreeFileError(f"{path}: not valid JSON: {e}") from e
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise TreeFileError(f"{path}: not a hierslam tree (format {FORMAT!r} expected)")
    if doc.get("version") != VERSION:
        raise TreeFileError(f"{path}: tree version {doc.get('version')!r}, expected {VERSION}")
    for key in ("levels", "nodes", "classes"):
        if not isinstance(doc.get(key), list):
            raise TreeFileError(f"{path}: {key!r} must be a list")
    return doc


@dataclass
class CheckResult:
    errors: list[str]
    summary: str


def check_tree(doc: dict, classes: ClassList | None = None) -> CheckResult:
    """Every rule of the format; ``classes`` (the dataset's list) must match exactly."""
    errs: list[str] = []
    nodes = doc["nodes"]
    try:
        for i, n in enumerate(nodes):
            if n.get("id") != i:
                errs.append(f"node {i}: id {n.get('id')!r}, expected {i} (ids are positions)")
            for k in ("name", "level", "parent", "index"):
                if k not in n:
                    errs.append(f"node {i}: no {k!r}")
        if errs:
            return CheckResult(errs, "")
        children: dict[int | None, list[dict]] = {}
        for n in nodes:
            p = n["parent"]
            if p is None:
                if n["level"] != 0:
                    errs.append(f"node {n['id']}: no parent but level {n['level']}")
            elif not (isinstance(p, int) and 0 <= p < n["id"]):
                errs.append(f"node {n['id']}: bad parent {p!r}")
                continue
            elif nodes[p]["level"] != n["level"] - 1:
                errs.append(f"node {n['id']}: level {n['level']} under a level "
                            f"{nodes[p]['level']} parent")
            sib = children.setdefault(p, [])
            if n["index"] != len(sib):
                errs.append(f"node {n['id']}: index {n['index']}, expected {len(sib)}")
            sib.append(n)
        depth = max(n["level"] for n in nodes) + 1 if nodes else 0
        want = [len(children.get(None, []))]
        for lvl in range(1, depth):
            want.append(max(len(children.get(n["id"], [])) for n in nodes
                            if n["level"] == lvl - 1))
        if doc["levels"] != want:
            errs.append(f"levels {doc['levels']} do not match the nodes (expected {want})")
        leaves = {n["id"] for n in nodes if n["id"] not in children}
        for lid in sorted(leaves):
            if nodes[lid]["level"] != depth - 1:
                errs.append(f"node {lid} ({nodes[lid]['name']!r}) is a leaf at level "
                            f"{nodes[lid]['level']}, not at the last level {depth - 1}")
        # group names unique, except a node continuing as the single child of itself
        seen: dict[str, int] = {}
        for n in nodes:
            key = name_key(n["name"])
            p = n["parent"]
            chain = p is not None and name_key(nodes[p]["name"]) == key \
                and len(children[p]) == 1
            if key in seen and not chain:
                errs.append(f"node {n['id']}: name {n['name']!r} already used by node "
                            f"{seen[key]}")
            seen.setdefault(key, n["id"])
        used: dict[int, int] = {}
        ids = set()
        for c in doc["classes"]:
            if c.get("id") in ids:
                errs.append(f"class id {c.get('id')} listed twice")
            ids.add(c.get("id"))
            leaf = c.get("leaf")
            if leaf not in leaves:
                errs.append(f"class {c.get('id')} ({c.get('name')!r}): leaf {leaf!r} is not "
                            "a leaf node")
            elif leaf in used:
                errs.append(f"class {c.get('id')}: leaf {leaf} is also class {used[leaf]}'s")
            else:
                used[leaf] = c.get("id")
        for lid in sorted(leaves - set(used)):
            errs.append(f"node {lid} ({nodes[lid]['name']!r}) is a leaf of no class "
                        "(an invented node)")
        if 0 not in ids:
            errs.append("void (class 0) is not mapped to a leaf")
        if classes is not None:
            want_ids = {c.id: c.name for c in classes.classes}
            have = {c.get("id"): c.get("name") for c in doc["classes"]}
            for cid in sorted(set(want_ids) - set(have)):
                errs.append(f"class {cid} ({want_ids[cid]!r}) of {classes.source} has no leaf")
            for cid in sorted(set(have) - set(want_ids), key=str):
                errs.append(f"class {cid} is not in {classes.source}")
            for cid in sorted(set(have) & set(want_ids)):
                if have[cid] != want_ids[cid]:
                    errs.append(f"class {cid}: name {have[cid]!r}, {classes.source} says "
                                f"{want_ids[cid]!r}")
    except (KeyError, TypeError) as e:
        errs.append(f"malformed tree: {e!r}")
        return CheckResult(errs, "")
    levels = doc["levels"]
    summary = (f"ok: {len(levels)} levels, sizes {'+'.join(map(str, levels))}="
               f"{sum(levels)}, {len(doc['classes'])} classes")
    return CheckResult(errs, summary)
