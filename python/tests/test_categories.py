"""The function seeding: human top categories from WordNet, the hold, and the shipped trees
it builds (valid, within their D limits, rebuilt byte for byte by their documented commands,
agreeing with ScanNet's curated groupings as issue 15 asks)."""
import json
import os

import pytest

from conftest import REPO, needs_wordnet, shared_labels
from hierslam_tree import categories
from hierslam_tree.agreement import agreement, curated
from hierslam_tree.backends.base import Backend
from hierslam_tree.builder import BuildError, TreeBuilder
from hierslam_tree.cli import main
from hierslam_tree.inputs import load_classes
from hierslam_tree.treefile import check_tree, tree_document

TREES = os.path.join(REPO, "data", "trees")
OBJECTS = categories.OBJECTS

# The documented build commands (docs/tree_builder.md, "Shipped trees"), and each tree's D limit.
SHIPPED = {
    "replica": ("replica_info_semantic_room0.json", ["--hold", "1", "--branching", "4"], 30),
    "scannet": ("scannetv2-labels.combined.tsv", ["--hold", "3", "--branching", "4"], 80),
    "scannet_nyu40": (None, ["--hold", "1", "--branching", "5"], None),
}


def _classes_path(list_name):
    if list_name is None:
        return os.path.join(TREES, "nyu40_classes.txt")
    if shared_labels() is None:
        pytest.skip("real class lists not found (set HIERSLAM_SHARED_DATA)")
    return os.path.join(shared_labels(), list_name)


def _path_names(doc, label):
    """The node names from the top down to the leaf of class ``label``."""
    nodes = doc["nodes"]
    n = nodes[next(c["leaf"] for c in doc["classes"] if c["name"] == label)]
    out = []
    while n is not None:
        out.append(n["name"])
        n = nodes[n["parent"]] if n["parent"] is not None else None
    return out[::-1]


# -- the rules --------------------------------------------------------------------------------
def test_places_and_categories_are_fixed_and_distinct():
    assert categories.PLACES == ("building structure", "furnishings", "household objects")
    names = [c.name for c in categories.CATEGORIES]
    assert len(set(names)) == len(names) and not set(names) & set(categories.PLACES)
    assert categories.categories_of("furnishings") == [
        "seating", "tables and counters", "beds", "storage furniture", "large appliances"]
    assert categories.WAITING == (OBJECTS,)


@pytest.mark.parametrize("gloss,category", [
    ("footwear worn on the feet", "textiles and clothing"),
    ("a utensil used in preparing food", "kitchenware"),
    ("a fixture fixed to the wall for lighting", "walls floors and ceilings"),  # first keyword wins
    ("an apparatus that prints; used with a computer", "appliances and electronics"),
    ("a thin strip", None),
])
def test_gloss_keywords(gloss, category):
    found = categories._by_gloss(gloss)
    assert (found.name if found else None) == category


@needs_wordnet
@pytest.mark.parametrize("word,category", [
    ("toaster", "appliances and electronics"),        # a kitchen appliance is an appliance
    ("microwave", "appliances and electronics"),
    ("refrigerator", "large appliances"),             # white goods stand with the furniture
    ("towel", "textiles and clothing"),
    ("pillow", "textiles and clothing"),              # WordNet: padding
    ("cushion", "textiles and clothing"),             # the pillow, not the shock absorber
    ("lamp", "fixtures and lighting"),                # WordNet: furniture; "lamp" is nearer
    ("sink", "fixtures and lighting"),
    ("sofa", "seating"), ("desk", "tables and counters"), ("bed", "beds"),
    ("bookcase", "storage furniture"),
    ("wall", "walls floors and ceilings"), ("ceiling", "walls floors and ceilings"),
    ("windowsill", "walls floors and ceilings"),      # a structural member
    ("door", "doors windows and stairs"), ("stairs", "doors windows and stairs"),
    ("doorknob", "doors windows and stairs"),         # no landmark: part of a door ('#p')
    ("cup", "kitchenware"), ("frying pan", "kitchenware"),
    ("monitor", "appliances and electronics"), ("laptop", "appliances and electronics"),
    ("picture", "decoration books and leisure"), ("guitar", "decoration books and leisure"),
    ("book", "decoration books and leisure"),
    ("box", "containers tools and supplies"), ("broom", "containers tools and supplies"),
    ("person", "living things and food"), ("plant", "living things and food"),
])
def test_category_of_a_word(word, category):
    from hierslam_tree.backends.wordnet import choose_function_sense
    from hierslam_tree.wordnet import WordNet
    wn = WordNet()
    assert categories.category_of(wn, choose_function_sense(wn, word)).name == category


@needs_wordnet
def test_reader_gives_part_holonyms_and_domains():
    from hierslam_tree.wordnet import WordNet
    wn = WordNet()
    wall = wn.synset("04546855")
    assert "02913152" in wall.holonyms                      # part of a building
    plant = wn.synset("00017222")
    assert plant.domains == ("06066555",)                   # botany
    assert wall.hypernyms == ("03894379",)                  # partition, as before


@needs_wordnet
def test_specialist_senses():
    from hierslam_tree.wordnet import WordNet
    wn = WordNet()
    assert categories.specialist(wn, "03528901")            # home plate: (baseball)
    assert not categories.specialist(wn, "03959485")        # the dish
    assert not categories.specialist(wn, "00017222")        # the plant: botany is a category's


@needs_wordnet
def test_a_dataset_synset_must_name_the_class():
    from hierslam_tree.backends.wordnet import names_the_class
    from hierslam_tree.wordnet import WordNet
    wn = WordNet()
    assert names_the_class(wn, "03001627", "office chair")   # chair
    assert not names_the_class(wn, "03238131", "recliner chair")   # ScanNet's: a dress rack


# -- the seeding in the builder ------------------------------------------------------------------
class Assigner(Backend):
    """Assigns from a table (place or category, whichever is asked); groups in pairs."""

    name = "assigner"

    def __init__(self, table):
        self.table = table
        self.requests = []

    def answer(self, request):
        self.requests.append(request)
        if request.task == "assign":
            out = {}
            for n in request.names:
                place, cat = self.table[n]
                out.setdefault(place if place in request.groups else cat, []).append(n)
            return json.dumps({"groups": out})
        names = sorted(request.names)
        return json.dumps({"groups": {f"pair {names[i]}": names[i:i + 2]
                                      for i in range(0, len(names), 2)}})


def test_function_seeding_two_tiers_and_hold(tmp_path):
    p = tmp_path / "c.txt"
    p.write_text("wall\ndoor\nchair\ntable\ncup\nplate\ntowel\n")
    cl = load_classes(str(p))
    table = {"void": ("building structure", "walls floors and ceilings"),
             "wall": ("building structure", "walls floors and ceilings"),
             "door": ("building structure", "doors windows and stairs"),
             "chair": ("furnishings", "seating"), "table": ("furnishings", "tables and counters"),
             "cup": (OBJECTS, "kitchenware"), "plate": (OBJECTS, "kitchenware"),
             "towel": (OBJECTS, "textiles and clothing")}
    model = Assigner(table)
    top = TreeBuilder(model).build(cl.labels(), seed="function", hold=2)
    doc = tree_document("t", {}, top, cl)
    assert check_tree(doc, cl).errors == []
    assert [n.name for n in top] == list(categories.PLACES)
    # the objects wait two levels as one node; the layout's categories come at level 1
    assert _path_names(doc, "cup")[:5] == [OBJECTS, OBJECTS, OBJECTS, "kitchenware", "cup"]
    assert _path_names(doc, "chair")[:2] == ["furnishings", "seating"]
    assigns = [r for r in model.requests if r.task == "assign"]
    assert list(assigns[0].groups) == list(categories.PLACES)
    assert list(assigns[-1].groups) == categories.categories_of(OBJECTS)
    assert sorted(assigns[-1].names) == ["cup", "plate", "towel"]


def test_hold_needs_a_seeding_that_waits(tmp_path):
    with pytest.raises(BuildError, match="hold"):
        TreeBuilder(Assigner({})).build(["a", "b"], seed="size", hold=1)
    with pytest.raises(BuildError, match="hold"):
        TreeBuilder(Assigner({})).build(["a", "b"], seed="function", hold=-1)
    p = tmp_path / "c.txt"
    p.write_text("chair\ncup\n")
    assert main(["build", "--classes", str(p), "--backend", "wordnet", "--hold", "1",
                 "--out", str(tmp_path / "t.json")]) == 2


@needs_wordnet
def test_wordnet_function_tree(tmp_path):
    p = tmp_path / "c.txt"
    p.write_text("wall\nfloor\ndoor\nwindow\nchair\nsofa\ntable\nbed\ncabinet\nrefrigerator\n"
                 "toaster\ntowel\nshirt\ncup\nlamp\nmonitor\npicture\nbox\nplant\n")
    out = tmp_path / "t.json"
    args = ["build", "--classes", str(p), "--backend", "wordnet", "--seed-top", "function",
            "--hold", "1", "--out", str(out)]
    assert main(args) == 0
    first = out.read_bytes()
    assert main(args) == 0 and out.read_bytes() == first          # deterministic
    doc = json.loads(first)
    assert check_tree(doc, load_classes(str(p))).errors == []
    assert doc["source"]["seed_top"] == "function" and doc["source"]["hold"] == 1
    assert _path_names(doc, "toaster")[:3] == [OBJECTS, OBJECTS, "appliances and electronics"]
    assert _path_names(doc, "towel")[:3] == [OBJECTS, OBJECTS, "textiles and clothing"]
    assert _path_names(doc, "refrigerator")[:2] == ["furnishings", "large appliances"]
    assert _path_names(doc, "window")[:2] == ["building structure", "doors windows and stairs"]
    assert _path_names(doc, "void")[:2] == ["building structure", "walls floors and ceilings"]


# -- the shipped trees ---------------------------------------------------------------------------
@needs_wordnet
@pytest.mark.parametrize("tree", sorted(SHIPPED))
def test_shipped_tree_is_its_documented_build(tree, tmp_path, capsys):
    list_name, options, limit = SHIPPED[tree]
    classes = _classes_path(list_name)
    out = tmp_path / f"{tree}.json"
    assert main(["build", "--classes", classes, "--backend", "wordnet", "--seed-top", "function",
                 *options, "--out", str(out), "--name", tree]) == 0
    shipped = os.path.join(TREES, f"{tree}.json")
    with open(shipped, "rb") as f:
        assert out.read_bytes() == f.read(), f"{tree}.json is not what its command builds"
    doc = json.loads(out.read_bytes())
    assert check_tree(doc, load_classes(classes)).errors == []
    if limit is not None:
        assert sum(doc["levels"]) <= limit


def test_replica_tree_fits_every_room(capsys):
    for room in ("room0", "room1", "office4"):
        classes = _classes_path(f"replica_info_semantic_{room}.json")
        assert main(["check", os.path.join(TREES, "replica.json"), "--classes", classes]) == 0
    assert sum(json.load(open(os.path.join(TREES, "replica.json")))["levels"]) <= 30


@pytest.mark.parametrize("column,target", [("eigen13class", 0.45), ("nyu40class", 0.35)])
def test_scannet_tree_agrees_with_curated_groupings(column, target):
    table = _classes_path("scannetv2-labels.combined.tsv")     # the grouping columns: evaluation only
    with open(os.path.join(TREES, "scannet.json"), encoding="utf-8") as f:
        doc = json.load(f)
    level, nodes, ari = agreement(doc, curated(table, column))
    assert ari >= target, f"{column}: ARI {ari:.3f} at level {level} ({nodes} nodes)"
    assert sum(doc["levels"]) <= 80


@needs_wordnet
def test_size_seeding_still_builds_the_old_scannet_tree(tmp_path):
    table = _classes_path("scannetv2-labels.combined.tsv")
    out = tmp_path / "old.json"
    assert main(["build", "--classes", table, "--backend", "wordnet", "--seed-top", "size",
                 "--branching", "5", "--out", str(out), "--name", "scannet"]) == 0
    doc = json.loads(out.read_bytes())
    assert doc["levels"] == [3, 4, 5, 5, 5, 5, 5, 2, 4, 5, 5, 4, 5, 5, 5, 5]
    assert round(agreement(doc, curated(table, "nyu40class"))[2], 3) == 0.265
    assert round(agreement(doc, curated(table, "eigen13class"))[2], 3) == 0.337
