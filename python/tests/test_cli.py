"""The commands, the WordNet backend and the shipped trees."""
import json
import os

import pytest

from conftest import REPO, needs_wordnet
from hierslam_tree.cli import main

TREES = os.path.join(REPO, "data", "trees")


def _tree(tmp_path):
    classes = tmp_path / "classes.txt"
    classes.write_text("chair\nsofa\ntable\ndesk\ncup\nplate\nbowl\nwall\nfloor\nlamp\n")
    return classes


@needs_wordnet
def test_wordnet_build_check_show(tmp_path, capsys):
    classes, out, png = _tree(tmp_path), tmp_path / "t.json", tmp_path / "t.png"
    assert main(["build", "--classes", str(classes), "--backend", "wordnet",
                 "--out", str(out)]) == 0
    first = out.read_bytes()
    assert main(["build", "--classes", str(classes), "--backend", "wordnet",
                 "--out", str(out)]) == 0
    assert out.read_bytes() == first                          # deterministic
    capsys.readouterr()
    assert main(["check", str(out), "--classes", str(classes)]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    doc = json.loads(first)
    sizes = "+".join(map(str, doc["levels"]))
    assert last == f"ok: {len(doc['levels'])} levels, sizes {sizes}={sum(doc['levels'])}, 11 classes"
    assert main(["show", str(out), "--png", str(png)]) == 0
    shown = capsys.readouterr().out
    assert "chair" in shown and "<- class 0" in shown
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@needs_wordnet
def test_wordnet_senses():
    from hierslam_tree.backends.wordnet import choose_sense
    from hierslam_tree.wordnet import WordNet
    wn = WordNet()
    assert wn.synset(choose_sense(wn, "monitor")).lexname == "artifact"     # not the proctor
    assert "flora" in wn.synset(choose_sense(wn, "indoor-plant")).words    # not the factory
    assert wn.synset(choose_sense(wn, "books")).lexname == "artifact"


def test_check_reports_problems(tmp_path, capsys):
    classes = tmp_path / "c.txt"
    classes.write_text("chair\n")
    bad = {"format": "hierslam-tree", "version": 1, "name": "x", "source": {},
           "levels": [2, 1],
           "nodes": [{"id": 0, "name": "a", "level": 0, "parent": None, "index": 0},
                     {"id": 1, "name": "b", "level": 0, "parent": None, "index": 1},
                     {"id": 2, "name": "chair", "level": 1, "parent": 0, "index": 0}],
           "classes": [{"id": 1, "name": "chair", "leaf": 2}]}
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(bad))
    assert main(["check", str(path), "--classes", str(classes)]) == 1
    out = capsys.readouterr().out
    assert "node 1 'b' is a leaf at level 0" in out     # the first failing stage only
    ok_tree = {"format": "hierslam-tree", "version": 1, "name": "x", "source": {},
               "levels": [2, 1],
               "nodes": [{"id": 0, "name": "void", "level": 0, "parent": None, "index": 0},
                         {"id": 1, "name": "seat", "level": 0, "parent": None, "index": 1},
                         {"id": 2, "name": "void", "level": 1, "parent": 0, "index": 0},
                         {"id": 3, "name": "chairs", "level": 1, "parent": 1, "index": 0}],
               "classes": [{"id": 0, "name": "void", "leaf": 2},
                           {"id": 1, "name": "chairs", "leaf": 3}]}
    path.write_text(json.dumps(ok_tree))                 # a valid tree, not of this class list
    assert main(["check", str(path), "--classes", str(classes)]) == 1
    assert "class 1: name 'chairs'" in capsys.readouterr().out
    path.write_text("{")
    assert main(["check", str(path), "--classes", str(classes)]) == 2
    assert "bad.json: not valid JSON" in capsys.readouterr().err


@pytest.mark.parametrize("tree,classes,k", [
    ("replica.json", "replica_info_semantic_room0.json", 102),
    ("scannet.json", "scannetv2-labels.combined.tsv", 550),
    ("scannet_nyu40.json", None, 41),
])
def test_shipped_trees(tree, classes, k, capsys):
    from conftest import shared_labels
    if classes is None:
        classes = os.path.join(TREES, "nyu40_classes.txt")
    else:
        if shared_labels() is None:
            pytest.skip("real class lists not found (set HIERSLAM_SHARED_DATA)")
        classes = os.path.join(shared_labels(), classes)
    assert main(["check", os.path.join(TREES, tree), "--classes", classes]) == 0
    assert capsys.readouterr().out.strip().endswith(f", {k} classes")
