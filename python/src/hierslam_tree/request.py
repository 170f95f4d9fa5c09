"""What the builder asks a model, and how a model's answer is written.

A ``GroupingRequest`` is one question of the leaf-to-root loop:

- task "group": put ``names`` into groups (new ones, or the ``groups`` made
  so far on this level, which are given when names were omitted before);
- task "assign": put ``names`` into the fixed ``groups`` given (used for the
  geometric seeding of the top level: size or shape groups).

A model answers with a JSON object ``{"groups": {"group name": [member, ...]}}``.
The request is plain data so that a transcript can store it and a replay can
check that it is asked the same question again.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field


@dataclass
class GroupingRequest:
    """One question to the model."""

    task: str                      # "group" or "assign"
    level: int                     # 1 = grouping the leaves, 2 = grouping those groups, ...
    round: int                     # 1 = first ask on this level, 2.. = omitted names sent back
    names: list[str]               # the names to place
    groups: dict[str, list[str]] = field(default_factory=dict)  # groups so far / fixed groups
    hint: str = ""                 # what the fixed groups mean (assign only)

    def to_json(self) -> dict:
        return {"task": self.task, "level": self.level, "round": self.round,
                "names": list(self.names),
                "groups": {k: list(v) for k, v in self.groups.items()},
                "hint": self.hint}

    @classmethod
    def from_json(cls, d: dict) -> "GroupingRequest":
        return cls(d["task"], d["level"], d["round"], list(d["names"]),
                   {k: list(v) for k, v in d.get("groups", {}).items()}, d.get("hint", ""))


SYSTEM_PROMPT = (
    "You organise the object classes of indoor 3D scenes into a hierarchy of categories, "
    "built from the most specific level upwards. Group semantically similar items (by "
    "function, material, size or shape, as a person describing a room would). Use every "
    "item exactly once, spelled exactly as given; never invent items. Give each group a "
    "short, distinct, lower-case name. Answer with one JSON object only: "
    '{"groups": {"group name": ["item", ...], ...}}')


def render_messages(req: GroupingRequest) -> list[dict]:
    """The chat messages for one request (OpenAI chat-completions format)."""
    items = json.dumps(req.names, ensure_ascii=False)
    if req.task == "assign":
        user = (f"Put each of these items into exactly one of the fixed groups "
                f"{json.dumps(list(req.groups), ensure_ascii=False)}"
                f"{' (' + req.hint + ')' if req.hint else ''}. Do not create other groups.\n"
                f"Items: {items}")
    elif req.round == 1:
        n = len(req.names)
        lo, hi = max(2, n // 8), max(2, n // 2)
        user = (f"Group these {n} items into about {lo} to {hi} groups of similar things; "
                f"an item unlike all others may stay alone in a group named as itself.\n"
                f"Items: {items}")
    else:
        user = ("Some items were left out. Put each of them into one of the existing groups "
                "or into new groups. Existing groups: "
                f"{json.dumps(req.groups, ensure_ascii=False)}\nItems left out: {items}")
    return [{"role": "system", "content": SYSTEM_PROMPT}, {"role": "user", "content": user}]
