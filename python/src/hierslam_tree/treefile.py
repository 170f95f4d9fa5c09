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


_MAX_ID = 10_000_000


class _Refused(Exception):
    """The first stage of checks that fails; later stages would only repeat its cause."""


def _node(n: dict) -> str:
    return f"node {n['id']} '{n['name']}'"


def _klass(c: dict) -> str:
    return f"class {c['id']} '{c['name']}'"


def _ascii_lower(name: str) -> str:
    """Names compare without ASCII case ("Chair" and "chair" are one name), as in C++."""
    return "".join(chr(ord(c) + 32) if "A" <= c <= "Z" else c for c in name)


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _fields(doc: dict) -> None:
    errs = []
    levels = doc["levels"]
    for l, size in enumerate(levels):
        if not (_is_int(size) and 1 <= size <= 1_000_000):
            errs.append(f"levels[{l}] must be a positive integer")
    if not levels:
        errs.append("`levels` is empty")
    for i, n in enumerate(doc["nodes"]):
        if not isinstance(n, dict):
            errs.append(f"nodes[{i}] must be an object")
            continue
        what = f"node {n['id']}" if _is_int(n.get("id")) else f"nodes[{i}]"
        for k in ("id", "level", "index"):
            if not _is_int(n.get(k)):
                errs.append(f"{what}: `{k}` must be an integer")
        if not isinstance(n.get("name"), str):
            errs.append(f"{what}: `name` must be a string")
        if "parent" not in n:
            errs.append(f"{what}: `parent` is missing (null for a top node)")
        elif n["parent"] is not None and not _is_int(n["parent"]):
            errs.append(f"{what}: `parent` must be an integer")
    for i, c in enumerate(doc["classes"]):
        if not isinstance(c, dict):
            errs.append(f"classes[{i}] must be an object")
            continue
        what = f"class {c['id']}" if _is_int(c.get("id")) else f"classes[{i}]"
        for k in ("id", "leaf"):
            if not _is_int(c.get(k)):
                errs.append(f"{what}: `{k}` must be an integer")
        if not isinstance(c.get("name"), str):
            errs.append(f"{what}: `name` must be a string")
    if errs:
        raise _Refused(errs)


def _order_and_names(nodes: list) -> dict:
    """Node i has id i, its parent is listed before it, names are unique except for a node
    continuing as the single child of a node of its own name. Returns the children lists."""
    errs = []
    for i, n in enumerate(nodes):
        if n["id"] != i:
            errs.append(f"{_node(n)} at position {i} (node ids are their positions: "
                        f"expected id {i})")
        elif n["parent"] is not None and not 0 <= n["parent"] < len(nodes):
            errs.append(f"{_node(n)}: parent {n['parent']} does not exist")
        elif n["parent"] is not None and n["parent"] >= i:
            errs.append(f"{_node(n)}: parent {n['parent']} is listed after it "
                        "(parents come first)")
    if errs:
        raise _Refused(errs)
    children: dict = {}
    for n in nodes:
        children.setdefault(n["parent"], []).append(n)
    first_use: dict = {}
    for n in nodes:
        key = _ascii_lower(n["name"])
        p = n["parent"]
        continues_parent = p is not None and len(children[p]) == 1 \
            and _ascii_lower(nodes[p]["name"]) == key
        if key in first_use and not continues_parent:
            errs.append(f"{_node(n)}: name already used by {_node(nodes[first_use[key]])}")
        first_use.setdefault(key, n["id"])
    if errs:
        raise _Refused(errs)
    return children


def _structure(doc: dict, children: dict) -> int:
    """Levels, sibling indices, leaves at the last level, level sizes; returns the depth."""
    nodes, errs = doc["nodes"], []
    for n in nodes:  # parents come first, so a parent's level is checked before its child's
        p = n["parent"]
        if p is None and n["level"] != 0:
            errs.append(f"{_node(n)}: a top node (parent null) must be at level 0, "
                        f"not {n['level']}")
        elif p is not None and n["level"] != nodes[p]["level"] + 1:
            errs.append(f"{_node(n)}: level {n['level']} but its parent {_node(nodes[p])} is at "
                        f"level {nodes[p]['level']} (expected {nodes[p]['level'] + 1})")
    if errs:
        raise _Refused(errs)
    for p, kids in children.items():
        owner = "the top nodes" if p is None else f"the children of {_node(nodes[p])}"
        kids = sorted(kids, key=lambda n: (n["index"], n["id"]))
        for k, n in enumerate(kids):
            if k > 0 and kids[k - 1]["index"] == n["index"]:
                errs.append(f"{_node(kids[k - 1])} and {_node(n)} both have index {n['index']} "
                            f"among {owner}")
            elif n["index"] != k:
                errs.append(f"{_node(n)}: index {n['index']} among {owner} ({len(kids)} nodes: "
                            f"the indices must be 0..{len(kids) - 1})")
    if errs:
        raise _Refused(errs)
    depth = max(n["level"] for n in nodes) + 1
    for n in nodes:
        if n["id"] not in children and n["level"] != depth - 1:
            errs.append(f"{_node(n)} is a leaf at level {n['level']}, above the last level "
                        f"{depth - 1}")
    if errs:
        raise _Refused(errs)
    sizes = [len(children[None])] + [0] * (depth - 1)
    widest = [None] * depth
    for n in nodes:
        l = n["level"] + 1
        if l < depth and len(children.get(n["id"], [])) > sizes[l]:
            sizes[l], widest[l] = len(children[n["id"]]), n
    levels = doc["levels"]
    if len(levels) != depth:
        raise _Refused([f"`levels` has {len(levels)} entries but the nodes span {depth} levels"])
    for l in range(depth):
        if levels[l] != sizes[l]:
            errs.append(f"levels[{l}] = {levels[l]} but " + (
                f"there are {sizes[0]} top nodes" if l == 0 else
                f"the most children of a level-{l - 1} node is {sizes[l]} ({_node(widest[l])})"))
    if errs:
        raise _Refused(errs)
    return depth


def _classes(doc: dict, children: dict) -> None:
    """Unique ids in range, each mapped to its own leaf, every leaf mapped, void mapped."""
    nodes, errs = doc["nodes"], []
    classes = sorted(doc["classes"], key=lambda c: c["id"])
    mapped_by: dict = {}
    for k, c in enumerate(classes):
        leaf = c["leaf"]
        if not 0 <= c["id"] <= _MAX_ID:
            errs.append(f"{_klass(c)}: id out of range (0..{_MAX_ID})")
        elif k > 0 and classes[k - 1]["id"] == c["id"]:
            errs.append(f"{_klass(c)}: class id listed twice (also '{classes[k - 1]['name']}')")
        elif not 0 <= leaf < len(nodes):
            errs.append(f"{_klass(c)}: leaf {leaf} is not a node")
        elif leaf in children:
            errs.append(f"{_klass(c)}: leaf {_node(nodes[leaf])} is not a leaf (it has children)")
        elif leaf in mapped_by:
            errs.append(f"{_klass(c)}: {_node(nodes[leaf])} is already the leaf of "
                        f"{_klass(mapped_by[leaf])} (a class mapped twice)")
        else:
            mapped_by[leaf] = c
    if errs:
        raise _Refused(errs)
    for n in nodes:
        if n["id"] not in children and n["id"] not in mapped_by:
            errs.append(f"{_node(n)} is a leaf that no class maps to")
    if errs:
        raise _Refused(errs)
    if not any(c["id"] == 0 for c in classes):
        raise _Refused(["void (class 0) is not mapped to a leaf"])


def check_tree(doc: dict, classes: ClassList | None = None) -> CheckResult:
    """The rules of a tree file, the same as C++ ClassTree::parse enforces (one table of
    cases, tests/semantics/tree_rules.json, tests both); the checks run in stages and stop
    at the first stage that fails. ``classes`` (the dataset's list) must then match exactly.
    """
    try:
        if not doc["nodes"]:
            raise _Refused(["the tree has no nodes"])
        if not doc["classes"]:
            raise _Refused(["the tree has no classes"])
        _fields(doc)
        children = _order_and_names(doc["nodes"])
        _structure(doc, children)
        _classes(doc, children)
    except _Refused as refused:
        return CheckResult(list(refused.args[0]), "")
    errs: list[str] = []
    if classes is not None:
        want_ids = {c.id: c.name for c in classes.classes}
        have = {c["id"]: c["name"] for c in doc["classes"]}
        for cid in sorted(set(want_ids) - set(have)):
            errs.append(f"class {cid} ({want_ids[cid]!r}) of {classes.source} has no leaf")
        for cid in sorted(set(have) - set(want_ids)):
            errs.append(f"class {cid} is not in {classes.source}")
        for cid in sorted(set(have) & set(want_ids)):
            if have[cid] != want_ids[cid]:
                errs.append(f"class {cid}: name {have[cid]!r}, {classes.source} says "
                            f"{want_ids[cid]!r}")
    levels = doc["levels"]
    summary = (f"ok: {len(levels)} levels, sizes {'+'.join(map(str, levels))}="
               f"{sum(levels)}, {len(doc['classes'])} classes")
    return CheckResult(errs, summary)
