"""The validator: what of a model's answer can be kept.

An answer is split, against the names that were asked about, into
- grouped: names placed in a group (matched back to the exact asked spelling,
  forgiving case, separators, number and one-letter typos; see ``names``);
- invented: names the model wrote that match nothing asked (dropped);
- omitted: asked names it did not place (sent back by the builder).
A name placed twice stays in its first group.  Nested answers
(``{"furniture": {"seating": ["chair"]}}``) are flattened into the outer group.
"""
from __future__ import annotations

import json
import re
from dataclasses import dataclass, field

from .names import NameMatcher


class AnswerError(ValueError):
    """The answer is not a JSON object of groups at all."""


@dataclass
class Verdict:
    """The validator's split of one answer."""

    grouped: dict[str, list[str]] = field(default_factory=dict)
    invented: list[str] = field(default_factory=list)
    omitted: list[str] = field(default_factory=list)
    duplicates: list[str] = field(default_factory=list)
    unknown_groups: list[str] = field(default_factory=list)   # assign: groups not offered


_FENCE = re.compile(r"```(?:json)?\s*(.*?)```", re.S)


def parse_answer(text: str) -> list[tuple[str, list]]:
    """The (group name, members) pairs of an answer, in the answer's order."""
    if not isinstance(text, str) or not text.strip():
        raise AnswerError("empty answer")
    m = _FENCE.search(text)
    body = m.group(1) if m else text
    start, end = body.find("{"), body.rfind("}")
    if start < 0 or end <= start:
        raise AnswerError("no JSON object in the answer")
    try:
        data = json.loads(body[start:end + 1])
    except json.JSONDecodeError as e:
        raise AnswerError(f"answer is not valid JSON: {e}") from e
    if isinstance(data, dict) and "groups" in data:
        data = data["groups"]
    pairs: list[tuple[str, list]] = []
    if isinstance(data, dict):
        pairs = [(str(k), v if isinstance(v, (list, dict)) else [v]) for k, v in data.items()]
    elif isinstance(data, list):        # [{"name": ..., "members"/"items": [...]}, ...]
        for g in data:
            if isinstance(g, dict) and "name" in g:
                members = g.get("members", g.get("items", g.get("children", [])))
                pairs.append((str(g["name"]), members))
    if not pairs:
        raise AnswerError("the answer holds no groups")
    return pairs


def _flatten(members) -> list:
    if isinstance(members, dict):
        out = []
        for v in members.values():
            out.extend(_flatten(v))
        return out
    if isinstance(members, list):
        out = []
        for v in members:
            out.extend(_flatten(v) if isinstance(v, (list, dict)) else [v])
        return out
    return [members]


def validate(text: str, asked: list[str], groups_so_far: dict[str, list[str]],
             fixed_groups: bool = False) -> Verdict:
    """Split ``text`` into grouped / invented / omitted names of ``asked``.

    Group names matching one of ``groups_so_far`` (same key) are mapped onto
    it.  With ``fixed_groups`` only those groups may be used; members put
    elsewhere count as omitted.
    """
    pairs = parse_answer(text)
    items = NameMatcher(asked)
    existing = NameMatcher(list(groups_so_far))
    v = Verdict()
    placed: set[str] = set()
    for gname, members in pairs:
        gname = " ".join(gname.split())
        target = existing.match(gname) if gname else None
        if fixed_groups and target is None:
            v.unknown_groups.append(gname)
            continue
        gname = target or gname or "group"
        for raw in _flatten(members):
            hit = items.match(raw) if isinstance(raw, str) else None
            if hit is None:
                v.invented.append(str(raw))
            elif hit in placed:
                v.duplicates.append(hit)
            else:
                placed.add(hit)
                v.grouped.setdefault(gname, []).append(hit)
    v.omitted = [n for n in asked if n not in placed]
    return v
