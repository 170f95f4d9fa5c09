"""check_tree on the shared table of tree rules (tests/semantics/tree_rules.json), the table
C++ ClassTree::parse is tested on too: one set of rules, enforced the same by both."""
import copy
import glob
import json
import os

import pytest

from conftest import REPO
from hierslam_tree.treefile import check_tree, load_tree

TABLE = os.path.join(REPO, "tests", "semantics", "tree_rules.json")


def _apply(doc, patch):
    """The three operations of RFC 6902 the table uses (replace, add, remove)."""
    doc = copy.deepcopy(doc)
    for op in patch:
        *parents, last = op["path"].lstrip("/").split("/")
        target = doc
        for key in parents:
            target = target[int(key)] if isinstance(target, list) else target[key]
        if isinstance(target, list):
            if op["op"] == "add" and last == "-":
                target.append(op["value"])
            elif op["op"] == "add":
                target.insert(int(last), op["value"])
            elif op["op"] == "remove":
                del target[int(last)]
            else:
                target[int(last)] = op["value"]
        elif op["op"] == "remove":
            del target[last]
        else:
            target[last] = op["value"]
    return doc


def _cases():
    with open(TABLE, encoding="utf-8") as f:
        table = json.load(f)
    return [pytest.param(table["base"], c, id=c["name"]) for c in table["cases"]]


@pytest.mark.parametrize("base,case", _cases())
def test_shared_rule(base, case):
    result = check_tree(_apply(base, case["patch"]))
    if case.get("accepted"):
        assert result.errors == [], result.errors
        return
    assert result.errors, f"{case['name']}: accepted"
    assert any(all(w in e for w in case["words"]) for e in result.errors), result.errors


def test_table_is_large_enough():
    assert len(_cases()) >= 20


@pytest.mark.parametrize("path", sorted(glob.glob(os.path.join(REPO, "data", "trees", "*.json"))))
def test_shipped_trees_pass(path):
    assert check_tree(load_tree(path)).errors == []
