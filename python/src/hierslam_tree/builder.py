"""The loop-based critic: growing the tree leaf to root.

For each level (starting from the class labels) the builder asks the model to
group the current names, keeps what the validator accepts, drops invented
names and sends the omitted ones back together with the groups made so far,
until nothing is omitted or ``max_rounds`` asks were made; leftovers then go
to the closest existing group (``closest_group``).  The groups become the
names of the next level.  It stops when a level has ``theta`` or fewer names
(the reference code's ``while len(names) > 4``); these are the top nodes.

Optionally the top level is seeded with fixed groups: geometric ones (size or
shape), or the human categories of ``categories`` ("function"): where a thing
stands (building structure, furnishings, household objects), then, within
each, what it is for (seating, storage, kitchenware, textiles ...).  The
classes are first assigned to the seed groups (for a two-tier seeding, then to
the sub-groups of their seed), and a tree is grown under each group; ``hold``
keeps the seeding's waiting groups one node for that many more levels, so
that the others are split first.  Group names are unique across the tree; the
only repeated names are chains where a node continues as the single child of itself, which
is how every leaf ends at the last level.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field

from . import categories
from .backends.base import Backend
from .names import name_key
from .request import GroupingRequest
from .validator import AnswerError, validate

log = logging.getLogger("hierslam_tree")

SEEDS = {
    "size": (["small", "medium", "large"],
             "by physical size: small hand-held objects, medium furniture-sized things, "
             "large room structure"),
    "shape": (["multi-plane", "single-plane", "other"],
              "by shape: objects made of several planes, flat single-plane things, others"),
    "function": (list(categories.PLACES),
                 "by where things stand: the building's shell (walls, floors, ceilings, "
                 "doors, windows, stairs), furnishings standing on the floor, household "
                 "objects fitted, placed, used and put away (living things and food too)"),
}
# Two-tier seedings: a seed group -> its fixed sub-groups and what they mean.
SUBSEEDS = {
    "function": {p: (categories.categories_of(p), f"by what the {p} are for")
                 for p in categories.PLACES},
}
# Seed groups that can wait (``hold``) before their sub-groups split them.
WAITING = {"function": categories.WAITING}
MAX_LEVELS = 32


class BuildError(RuntimeError):
    """The tree cannot be built (e.g. the model never groups anything)."""


@dataclass
class Node:
    """A node of the tree being built; ``label`` is set on class leaves."""

    name: str
    children: list["Node"] = field(default_factory=list)
    label: str | None = None


@dataclass
class BuildStats:
    """What happened during a build, for the log."""

    asks: int = 0
    invented: int = 0
    omitted: int = 0
    fallbacks: int = 0
    garbage: int = 0


def _bigrams(s: str) -> set[str]:
    s = f" {s} "
    return {s[i:i + 2] for i in range(len(s) - 1)}


def closest_group(name: str, groups: dict[str, list[str]]) -> str:
    """The deterministic fallback: the group whose name or members look most like ``name``.

    Similarity is the Dice coefficient of character bigrams of the name keys,
    the best over the group's name and its members; ties go to the group made
    first.
    """
    key = _bigrams(name_key(name))
    best, best_score = None, -1.0
    for g, members in groups.items():
        score = 0.0
        for other in [g] + members:
            ob = _bigrams(name_key(other))
            score = max(score, 2 * len(key & ob) / (len(key) + len(ob)))
        if score > best_score:
            best, best_score = g, score
    return best


class TreeBuilder:
    """Runs the loop against one backend."""

    def __init__(self, backend: Backend, theta: int = 4, max_rounds: int = 5):
        if theta < 1:
            raise ValueError("theta must be at least 1")
        if max_rounds < 1:
            raise ValueError("max_rounds must be at least 1")
        self.backend = backend
        self.theta = theta
        self.max_rounds = max_rounds
        self.stats = BuildStats()
        self.used_names: set[str] = set()

    # -- one level -------------------------------------------------------------------------
    def ask_level(self, names: list[str], level: int, fixed: list[str] | None = None,
                  hint: str = "") -> dict[str, list[str]]:
        """Place every name of ``names`` into a group; returns group -> members."""
        groups: dict[str, list[str]] = {g: [] for g in (fixed or [])}
        pending = list(names)
        for rnd in range(1, self.max_rounds + 1):
            req = GroupingRequest("assign" if fixed else "group", level, rnd, pending,
                                  {g: list(m) for g, m in groups.items()}, hint)
            self.stats.asks += 1
            text = self.backend.answer(req)
            try:
                verdict = validate(text, pending, groups, fixed_groups=bool(fixed))
            except AnswerError as e:
                self.stats.garbage += 1
                log.warning("level %d round %d: unusable answer (%s); asking again",
                            level, rnd, e)
                continue
            self.stats.invented += len(verdict.invented)
            if verdict.invented:
                log.info("level %d round %d: dropped invented names %s", level, rnd,
                         verdict.invented[:10])
            for g, members in verdict.grouped.items():
                groups.setdefault(g, []).extend(members)
            pending = verdict.omitted
            if not pending:
                break
            self.stats.omitted += len(pending)
            log.info("level %d round %d: %d names omitted, sending them back", level, rnd,
                     len(pending))
        for n in pending:                       # the cap: deterministic fallback
            self.stats.fallbacks += 1
            if any(groups.values()) or fixed:
                target = closest_group(n, {g: m for g, m in groups.items()
                                           if m or fixed})
                groups[target].append(n)
            else:
                groups[n] = [n]
        return {g: m for g, m in groups.items() if m}

    def _unique_group_names(self, groups: dict[str, list[str]]) -> dict[str, list[str]]:
        """Rename groups whose name is already used in the tree (pass-throughs excepted)."""
        out: dict[str, list[str]] = {}
        for g, members in groups.items():
            if len(members) == 1 and name_key(members[0]) == name_key(g):
                out[members[0]] = members          # a node continuing as its own child
                continue
            name, k = g, 1
            while name_key(name) in self.used_names or name in out:
                k += 1
                name = f"{g} group" if k == 2 else f"{g} group {k - 1}"
            self.used_names.add(name_key(name))
            out[name] = members
        return out

    # -- whole trees -----------------------------------------------------------------------
    def grow(self, labels: list[str], first_level: int = 1) -> list[Node]:
        """Grow a tree over ``labels`` leaf to root; returns the top nodes."""
        current = {lab: Node(lab, label=lab) for lab in labels}
        self.used_names.update(name_key(lab) for lab in labels)
        level = first_level
        while len(current) > self.theta:
            if level - first_level >= MAX_LEVELS:
                raise BuildError(f"no top level after {MAX_LEVELS} levels")
            groups = self._unique_group_names(self.ask_level(list(current), level))
            if len(groups) >= len(current):
                raise BuildError(f"level {level}: the model made no grouping "
                                 f"({len(current)} names gave {len(groups)} groups)")
            nxt = {}
            for g, members in groups.items():
                if len(members) == 1 and members[0] == g:
                    nxt[g] = Node(g, [current[g]])
                else:
                    nxt[g] = Node(g, [current[m] for m in members])
            current = nxt
            level += 1
        return list(current.values())

    def build(self, labels: list[str], seed: str | None = None, hold: int = 0) -> list[Node]:
        """The top nodes of the whole tree, every leaf at the same depth.

        ``hold``: levels the seeding's waiting groups (``WAITING``) stay one node.
        """
        if not labels:
            raise BuildError("no classes")
        if hold < 0 or (hold and not WAITING.get(seed)):
            raise BuildError(f"hold {hold}: needs a seeding with waiting groups "
                             f"({', '.join(WAITING)}) and must not be negative")
        if seed is None:
            top = self.grow(labels)
        else:
            if seed not in SEEDS:
                raise BuildError(f"unknown seeding {seed!r} ({', '.join(SEEDS)})")
            seeds, hint = SEEDS[seed]
            subseeds = SUBSEEDS.get(seed, {})
            assigned = self.ask_level(labels, 0, fixed=seeds, hint=hint)
            self.used_names.update(name_key(lab) for lab in labels)
            self.used_names.update(name_key(s) for s in seeds)
            for subs, _ in subseeds.values():
                self.used_names.update(name_key(s) for s in subs)
            waiting = WAITING.get(seed, ())
            top = [Node(s, self._held(s, self._grow_seed(members, subseeds.get(s)),
                                      hold if s in waiting else 0))
                   for s, members in assigned.items()]
        pad_leaves(top)
        return top

    def _grow_seed(self, labels: list[str], subs: tuple[list[str], str] | None) -> list[Node]:
        """The children of one seed group: grown trees, or its sub-groups with theirs."""
        if subs is None:
            return self.grow(labels)
        groups, hint = subs
        assigned = self.ask_level(labels, 0, fixed=groups, hint=hint)
        return [Node(g, self.grow(members)) for g, members in assigned.items()]

    @staticmethod
    def _held(name: str, children: list[Node], levels: int) -> list[Node]:
        """``children`` below ``levels`` more nodes of ``name``, each the single child of
        the one above (a seed group that waits before its sub-groups split it)."""
        for _ in range(levels):
            children = [Node(name, children)]
        return children


def depth(node: Node) -> int:
    """Levels from ``node`` down to its deepest leaf (a leaf has depth 1)."""
    return 1 + max((depth(c) for c in node.children), default=0)


def pad_leaves(top: list[Node]) -> None:
    """Extend shallow leaves with single-child chains so every leaf is at the last level."""
    target = max(depth(n) for n in top)

    def walk(node: Node, d: int) -> None:
        if not node.children:
            while d < target:
                node.children = [Node(node.name, label=node.label)]
                node.label = None
                node = node.children[0]
                d += 1
            return
        for c in node.children:
            walk(c, d + 1)

    for n in top:
        walk(n, 1)
