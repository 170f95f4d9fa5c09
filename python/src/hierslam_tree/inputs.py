"""Reading class lists: a plain list, Replica info_semantic.json, or an id table.

Every loader returns a ``ClassList``: the dataset's classes with their own ids,
void (id 0) first, each with a label that is unique under ``name_key`` (the
name the model sees) and, where the dataset gives one, a WordNet synset id.

Formats
- plain list (any other extension): one name a line; ids 1..K in file order,
  void 0 added in front.  Blank lines and lines starting with '#' are skipped.
- ``*.json``: Replica's ``info_semantic.json`` (``classes``: objects with
  ``id`` and ``name``); void 0 is added when the file lacks id 0.
- ``*.tsv`` / ``*.csv``: a table with a header, e.g. ScanNet's
  ``scannetv2-labels.combined.tsv`` (id column ``id``, names ``raw_category``,
  synsets ``wnsynsetid``) or ``nyu40_labels.csv`` (``nyu40id``, ``nyu40class``).
  Rows sharing an id are one class: its name is the first row's, the other
  names become aliases, its synset the first one given.  No grouping column
  (``nyu40class``, ``eigen13class``, ``mpcat40`` ...) is read here.
"""
from __future__ import annotations

import csv
import json
import os
import re
from dataclasses import dataclass, field

from .names import name_key, unique_labels

VOID_ID = 0
VOID_NAME = "void"
_SYNSET = re.compile(r"^n(\d{8})$")


class InputError(ValueError):
    """A class list that cannot be read; the message names the file."""


@dataclass
class ClassInfo:
    """One dataset class."""

    id: int
    name: str
    label: str = ""
    synset: str | None = None          # WordNet 3.0 noun offset, e.g. "03001627"
    aliases: list[str] = field(default_factory=list)


@dataclass
class ClassList:
    """The classes of one dataset, void first, ids as the dataset gives them."""

    classes: list[ClassInfo]
    source: str                        # file name (no directory) for the tree's "source"
    kind: str                          # "list", "replica" or "table"

    def labels(self) -> list[str]:
        return [c.label for c in self.classes]

    def by_label(self) -> dict[str, ClassInfo]:
        return {c.label: c for c in self.classes}


def load_classes(path: str) -> ClassList:
    """Read a class list, choosing the format by the file's extension."""
    if not os.path.isfile(path):
        raise InputError(f"{path}: no such file")
    ext = os.path.splitext(path)[1].lower()
    try:
        with open(path, encoding="utf-8-sig") as f:
            text = f.read()
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: cannot read: {e}") from e
    if ext == ".json":
        classes, kind = _replica(path, text), "replica"
    elif ext in (".tsv", ".csv"):
        classes, kind = _table(path, text, "\t" if ext == ".tsv" else ","), "table"
    else:
        classes, kind = _plain(path, text), "list"
    return _finish(path, classes, kind)


def _plain(path: str, text: str) -> list[ClassInfo]:
    names = [ln.strip() for ln in text.splitlines()]
    names = [n for n in names if n and not n.startswith("#")]
    if not names:
        raise InputError(f"{path}: the class list is empty")
    out = []
    for i, n in enumerate(names, 1):
        if name_key(n) == VOID_NAME:
            raise InputError(f"{path}: line {i} names 'void'; void (id 0) is added by the tool")
        out.append(ClassInfo(i, n))
    return out


def _replica(path: str, text: str) -> list[ClassInfo]:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise InputError(f"{path}: not valid JSON: {e}") from e
    entries = data.get("classes") if isinstance(data, dict) else None
    if not isinstance(entries, list) or not entries:
        raise InputError(f"{path}: expected a JSON object with a non-empty 'classes' list "
                         "(Replica info_semantic.json)")
    out, seen = [], set()
    for k, e in enumerate(entries):
        if not isinstance(e, dict) or not isinstance(e.get("id"), int) \
                or not isinstance(e.get("name"), str) or not e["name"].strip():
            raise InputError(f"{path}: classes[{k}] needs an integer 'id' and a 'name'")
        if e["id"] in seen:
            raise InputError(f"{path}: class id {e['id']} appears twice")
        seen.add(e["id"])
        out.append(ClassInfo(e["id"], e["name"].strip()))
    return out


def _pick(header: list[str], exact: tuple[str, ...], suffixes: tuple[str, ...]) -> int | None:
    lower = [h.strip().lower() for h in header]
    for name in exact:
        if name in lower:
            return lower.index(name)
    for i, h in enumerate(lower):
        if h.endswith(suffixes):
            return i
    return None


def _table(path: str, text: str, delim: str) -> list[ClassInfo]:
    rows = list(csv.reader(text.splitlines(), delimiter=delim))
    rows = [r for r in rows if any(c.strip() for c in r)]
    if not rows:
        raise InputError(f"{path}: the table is empty")
    header = rows[0]
    id_col = _pick(header, ("id",), ("id",))
    if id_col is None:
        raise InputError(f"{path}: no id column in the header (expected 'id' or a column "
                         f"ending in 'id'; found: {', '.join(header)})")
    name_col = _pick(header, ("raw_category", "category", "name"), ("class", "name"))
    if name_col is None:
        raise InputError(f"{path}: no name column in the header (expected 'raw_category', "
                         f"'category', 'name' or a column ending in 'class')")
    syn_col = _pick(header, ("wnsynsetid",), ())
    by_id: dict[int, ClassInfo] = {}
    for line, r in enumerate(rows[1:], 2):
        if len(r) <= max(id_col, name_col):
            raise InputError(f"{path}: line {line} has too few columns")
        try:
            cid = int(r[id_col])
        except ValueError:
            raise InputError(f"{path}: line {line}: id {r[id_col]!r} is not an integer") from None
        name = r[name_col].strip()
        if not name:
            raise InputError(f"{path}: line {line}: empty class name")
        syn = None
        if syn_col is not None and syn_col < len(r):
            m = _SYNSET.match(r[syn_col].strip())
            syn = m.group(1) if m else None
        c = by_id.get(cid)
        if c is None:
            by_id[cid] = ClassInfo(cid, name, synset=syn)
        else:
            if name not in c.aliases and name != c.name:
                c.aliases.append(name)
            c.synset = c.synset or syn
    if not by_id:
        raise InputError(f"{path}: the table has a header but no rows")
    return list(by_id.values())


def _finish(path: str, classes: list[ClassInfo], kind: str) -> ClassList:
    if any(c.id == VOID_ID for c in classes):
        void = next(c for c in classes if c.id == VOID_ID)
        classes = [void] + [c for c in classes if c.id != VOID_ID]
    else:
        classes = [ClassInfo(VOID_ID, VOID_NAME)] + classes
    if any(c.id < 0 for c in classes):
        raise InputError(f"{path}: class ids must not be negative")
    for c, label in zip(classes, unique_labels([c.name for c in classes])):
        c.label = label
    return ClassList(classes, os.path.basename(path), kind)
