"""The offline WordNet backend: deterministic answers from the WordNet hierarchy.

For a set of class labels it first makes a *plan*, a tree over the labels:

1. each class gets one noun synset: ScanNet's ``wnsynsetid`` where the table
   gives one, else a sense of its name chosen with an indoor-scene bias
   (``choose_sense``); names WordNet lacks are taken as artifacts, and void
   has none (it stays a category of its own);
2. the hypernym paths of these synsets are merged into one tree, chains of
   single children are collapsed, small groups are spliced into their parent
   while it keeps at most ``branching`` children, and groups with more are
   split into alphabetical parts;
3. a node's level counted from the leaves is its height.

It then answers the builder's requests from the plan: asked to group the
names of step s, it puts each name under its plan parent when that parent has
height s + 1, and passes it through (a group named as itself) otherwise;
names whose parent is the plan's root (loose top nodes) are gathered at once
into one group "other things".
"Assign" requests (seeding) are answered by rules: on the hypernyms for the
geometric seedings (size, shape), by ``categories`` (landmarks, lexicographer
files, domains, part holonyms, glosses) for the function seeding, where void
goes with the building.  On the function seeding's first question the senses
are chosen again with the categories in view (``choose_function_sense``), a
dataset's synset kept only where it names the class (``names_the_class``),
and a class's plan path then starts at the landmark that placed it.  No
grouping column of a dataset is read.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

from .. import categories
from ..inputs import VOID_ID, ClassList
from ..names import name_key
from ..request import GroupingRequest
from ..wordnet import WordNet
from .base import Backend

# WordNet 3.0 noun synsets used as landmarks.
ARTIFACT = "00021939"
ORGANISM = "00004475"
PHYSICAL = "00001930"
FOOD = "00021265"
SUBSTANCE = "00019613"
OUTDOOR = {"02914991",   # building complex (plant.n.01 is one)
           "03315023",   # facility
           "04524313"}   # vehicle
LARGE = {"04341686",     # structure (wall, door, stairs ...)
         "04362025",     # surface (floor, ceiling)
         "04105893"}     # room
MEDIUM = {"03405725",    # furniture
          "03528263",    # home appliance
          "00007846",    # person
          "04524313"}    # vehicle
FLAT = {"04362025", "04546855", "03221720", "04587648", "03882058",  # surface wall door window panel
        "03309808", "04187547", "03931044", "04057981", "02851099"}  # fabric sheet picture rug blind


def ancestors(wn: WordNet, offset: str) -> set[str]:
    """``offset`` and everything above it on any hypernym path."""
    out, todo = set(), [offset]
    while todo:
        o = todo.pop()
        if o not in out:
            out.add(o)
            todo.extend(wn.synset(o).hypernyms)
    return out


TANGIBLE = {"Tops", "animal", "artifact", "body", "food", "object", "person", "plant",
            "substance"}


def sense_penalty(wn: WordNet, offset: str) -> int:
    """0 indoor artifact, 1 other living or edible thing, 2 other physical, 3 abstract.

    A sense filed as abstract (a book as a written work) counts as abstract even
    where its hypernyms reach 'artifact'.
    """
    if wn.synset(offset).lexname not in TANGIBLE:
        return 3
    anc = ancestors(wn, offset)
    if anc & OUTDOOR:
        return 2
    if ARTIFACT in anc:
        return 0
    if anc & {ORGANISM, FOOD, SUBSTANCE}:
        return 1
    return 2 if PHYSICAL in anc else 3


def choose_sense(wn: WordNet, name: str) -> str | None:
    """The sense of a bare class name in an indoor scene.

    The lowest penalty wins (indoor artifacts before living things before other
    physical things before abstractions), WordNet's frequency order breaks ties:
    "monitor" is the screen, not the proctor; "plant" the flora, not the factory.
    """
    senses = wn.lookup(name)
    if not senses:
        return None
    return min(enumerate(senses), key=lambda p: (sense_penalty(wn, p[1]), p[0]))[1]


def choose_function_sense(wn: WordNet, name: str) -> str | None:
    """As ``choose_sense``, but among equally indoor senses one that a function
    category's landmark claims comes first ("cushion" the pillow, not the damper),
    then one of everyday usage: a sense filed under a topic domain no category
    names is a specialist's ("plate" is not baseball's home plate)."""
    senses = wn.lookup(name)
    if not senses:
        return None
    return min(enumerate(senses), key=lambda p: (sense_penalty(wn, p[1]),
                                                 not categories.has_landmark(wn, p[1]),
                                                 categories.specialist(wn, p[1]),
                                                 p[0]))[1]


def names_the_class(wn: WordNet, offset: str, name: str) -> bool:
    """Whether a word of ``name`` is a lemma word of the synset or of one above it.

    A dataset's synset that fails this (ScanNet gives "recliner chair" the synset of
    a dress rack) is not evidence about the class.
    """
    words = {b for w in name.lower().replace("-", " ").replace("_", " ").split()
             for b in wn.base_forms(w)}
    for o in ancestors(wn, offset):
        for lemma in wn.synset(o).words:
            if words & set(lemma.split("_")):
                return True
    return False


@dataclass
class PNode:
    """A node of the plan."""

    key: str                                   # synset offset, "leaf:<label>" or "part:<n>"
    name: str = ""
    children: list["PNode"] = field(default_factory=list)
    parent: "PNode | None" = None
    height: int = 0


class Plan:
    """A WordNet-derived tree over one set of labels."""

    def __init__(self, root: PNode):
        self.root = root
        self.by_name: dict[str, PNode] = {}
        self._index(root, None)

    def _index(self, node: PNode, parent: PNode | None) -> int:
        node.parent = parent
        if node is not self.root:
            self.by_name[node.name] = node
        node.height = 1 + max((self._index(c, node) for c in node.children), default=-1)
        return node.height


class WordNetBackend(Backend):
    """Answers grouping requests from WordNet, offline and deterministically."""

    name = "wordnet"

    def __init__(self, classes: ClassList, branching: int = 6, wordnet: WordNet | None = None):
        self.wn = wordnet or WordNet()
        self.branching = branching
        self.sense: dict[str, str | None] = {}
        self.is_void: set[str] = set()
        self.names: dict[str, tuple[str, str | None]] = {}   # label -> (name, given synset)
        self.function_senses = False
        for c in classes.classes:
            if c.id == VOID_ID:
                self.sense[c.label] = None
                self.is_void.add(c.label)
                continue
            syn = c.synset if c.synset and self._exists(c.synset) else None
            self.sense[c.label] = syn or choose_sense(self.wn, c.name) or ARTIFACT
            self.names[c.label] = (c.name, syn)
        self.used = {name_key(lab) for lab in self.sense}
        # Function seeding: a class assigned to its category keeps only the part of its
        # hypernym path below the landmark that put it there (the category is its top).
        self.cut: dict[str, str] = {}
        self.plans: dict[frozenset, Plan] = {}
        self.where: dict[str, Plan] = {}       # a name the builder holds -> its plan
        self.step: dict[int, int] = {}         # id(plan) -> groupings answered so far

    def _exists(self, offset: str) -> bool:
        try:
            self.wn.synset(offset)
            return True
        except KeyError:
            return False

    def describe(self) -> dict:
        return {"wordnet": "3.0", "branching": self.branching}

    # -- the plan ------------------------------------------------------------------------
    def _path(self, offset: str, cut: str | None = None) -> list[str]:
        """One root-to-synset path: the first one through 'artifact', else the first;
        with ``cut``, the first one through it, starting there."""
        paths = self.wn.hypernym_paths(offset)
        if cut is not None:
            through = [p for p in paths if cut in p]
            if through:
                best = next((p for p in through if ARTIFACT in p), through[0])
                return list(reversed(best[:best.index(cut) + 1]))
        best = next((p for p in paths if ARTIFACT in p), paths[0])
        return list(reversed(best))

    def _unique(self, candidates: list[str]) -> str:
        for c in candidates:
            if name_key(c) not in self.used:
                self.used.add(name_key(c))
                return c
        base, k = candidates[0], 2
        while name_key(f"{base} {k}") in self.used:
            k += 1
        self.used.add(name_key(f"{base} {k}"))
        return f"{base} {k}"

    def make_plan(self, labels: list[str]) -> Plan:
        root = PNode("root")
        made: dict[str, PNode] = {}
        for lab in labels:
            syn = self.sense.get(lab, ARTIFACT)
            parent = root
            if syn is not None:
                for off in self._path(syn, self.cut.get(lab)):
                    node = made.get(off)
                    if node is None:
                        node = made[off] = PNode(off)
                        parent.children.append(node)
                    parent = node
            parent.children.append(PNode("leaf:" + lab, lab))
        root.children = [self._collapse(c) for c in root.children]
        while len(root.children) == 1 and root.children[0].children:
            root.children = root.children[0].children
        self._splice(root)
        self._split(root)
        self._name(root)
        return Plan(root)

    def _collapse(self, node: PNode) -> PNode:
        """Replace every internal node that has a single child by that child."""
        node.children = [self._collapse(c) for c in node.children]
        return node.children[0] if len(node.children) == 1 else node

    def _splice(self, node: PNode) -> None:
        """Bottom up: merge the smallest child groups into ``node`` while it stays small."""
        for c in node.children:
            self._splice(c)
        while True:
            inner = [c for c in node.children if c.children]
            inner.sort(key=lambda c: len(c.children))
            for c in inner:
                if len(node.children) - 1 + len(c.children) <= self.branching:
                    i = node.children.index(c)
                    node.children[i:i + 1] = c.children
                    break
            else:
                return

    def _split(self, node: PNode) -> None:
        """Split a node with more than ``branching`` children into alphabetical parts."""
        for c in node.children:
            self._split(c)
        while len(node.children) > self.branching:
            kids = sorted(node.children, key=lambda c: self._label(c))
            parts = math.ceil(len(kids) / self.branching)
            size = math.ceil(len(kids) / parts)
            node.children = []
            for i in range(0, len(kids), size):
                node.children.append(PNode(f"part:{node.key}", "", kids[i:i + size]))

    def _label(self, node: PNode) -> str:
        if node.key.startswith("leaf:"):
            return node.name
        if node.key.startswith("part:"):
            return self._label(node.children[0])
        return self.wn.synset(node.key).name

    def _name(self, node: PNode, parent_name: str = "") -> None:
        """Give every group a name unique across the tree (labels keep theirs)."""
        for c in node.children:
            if c.key.startswith("leaf:"):
                continue
            if c.key.startswith("part:"):
                first, last = self._label(c.children[0]), self._label(c.children[-1])
                c.name = self._unique([f"{parent_name or 'things'} ({first} to {last})"])
            else:
                s = self.wn.synset(c.key)
                lemmas = [w.replace("_", " ") for w in s.words]
                c.name = self._unique(lemmas + [f"kinds of {lemmas[0]}"])
            self._name(c, c.name)

    # -- answering -----------------------------------------------------------------------
    def answer(self, request: GroupingRequest) -> str:
        if request.task == "assign":
            groups = list(request.groups)
            out = {g: [] for g in groups}
            for n in request.names:
                out[self._assign(n, groups)].append(n)
            return json.dumps({"groups": {g: m for g, m in out.items() if m}})
        names = request.names
        if all(n in self.sense for n in names) and not any(n in self.where for n in names):
            key = frozenset(names)
            plan = self.plans.get(key) or self.make_plan(names)
            self.plans[key] = plan
            self.step[id(plan)] = 0
            for n in names:
                self.where[n] = plan
        out: dict[str, list[str]] = {}
        advanced = set()
        for n in names:
            plan = self.where.get(n)
            if plan is None:                      # not ours: keep it as it is
                out.setdefault(n, []).append(n)
                continue
            s = self.step[id(plan)]
            node = plan.by_name[n]
            parent = node.parent
            if parent is plan.root:               # the plan's loose top nodes: one group
                g = self._top_name(plan)
            elif parent.height == s + 1:
                g = parent.name
            else:
                g = n
            out.setdefault(g, []).append(n)
            advanced.add(id(plan))
            self.where.setdefault(g, plan)
        for pid in advanced:
            self.step[pid] += 1
        return json.dumps({"groups": out})

    def _top_name(self, plan: Plan) -> str:
        node = plan.by_name.get("__top__")
        if node is None:
            node = PNode("top", self._unique(["other things", "miscellaneous", "other classes"]), [], None)
            plan.by_name["__top__"] = node
            plan.by_name[node.name] = node
            node.parent = plan.root
        return node.name

    # -- seeding -------------------------------------------------------------------------
    def _assign(self, label: str, groups: list[str]) -> str:
        if set(groups) == {"small", "medium", "large"}:
            return self._size(label)
        if set(groups) == {"multi-plane", "single-plane", "other"}:
            return self._shape(label)
        if set(groups) <= set(categories.PLACES) | set(categories.BY_NAME):
            return self._function(label, groups)
        return groups[-1]

    def _size(self, label: str) -> str:
        syn = self.sense.get(label)
        anc = ancestors(self.wn, syn) if syn else set()
        if syn is None or anc & LARGE:
            return "large"
        return "medium" if anc & MEDIUM else "small"

    def _shape(self, label: str) -> str:
        syn = self.sense.get(label)
        if syn is None:
            return "other"
        anc = ancestors(self.wn, syn)
        if anc & FLAT:
            return "single-plane"
        return "multi-plane" if anc & (MEDIUM | LARGE | {"03094503"}) else "other"

    def _function(self, label: str, groups: list[str]) -> str:
        """The place or the function category of a class, whichever is asked."""
        self._use_function_senses()
        cat = self._category(label)
        if cat.place in groups:
            return cat.place
        if cat.name in groups:
            self._cut_below(label)
            return cat.name
        return groups[-1]

    def _use_function_senses(self) -> None:
        """Once, on the function seeding's first question: senses chosen with the
        categories in view, and the dataset's synsets checked against the class names."""
        if self.function_senses:
            return
        self.function_senses = True
        for label, (name, given) in self.names.items():
            if given is not None and names_the_class(self.wn, given, name):
                continue
            self.sense[label] = choose_function_sense(self.wn, name) or given or ARTIFACT

    def _category(self, label: str) -> categories.Category:
        """The function category of a class; void is background, with the walls."""
        if label in self.is_void:
            return categories.CATEGORIES[0]
        return categories.category_of(self.wn, self.sense.get(label))

    def _cut_below(self, label: str) -> None:
        """Remember where the plan starts a class's path: at the landmark that placed it,
        else at its nearest landmark of any category (the levels above are the category)."""
        syn = self.sense.get(label)
        if syn is None:
            return
        cut = categories.classify(self.wn, syn)[1] or categories.nearest_landmark(self.wn, syn)
        if cut is not None:
            self.cut[label] = cut
