"""The validator loop against a scripted model that misbehaves."""
import json

import pytest

from hierslam_tree.backends.base import Backend
from hierslam_tree.builder import BuildError, TreeBuilder, closest_group
from hierslam_tree.inputs import load_classes
from hierslam_tree.names import NameMatcher, name_key
from hierslam_tree.treefile import check_tree, tree_document
from hierslam_tree.validator import AnswerError, parse_answer, validate


class Scripted(Backend):
    """Answers from a list of scripted replies; records the requests it got."""

    name = "scripted"

    def __init__(self, replies):
        self.replies = list(replies)
        self.requests = []

    def answer(self, request):
        self.requests.append(request)
        reply = self.replies.pop(0)
        return reply(request) if callable(reply) else reply


def _classes(tmp_path, names):
    p = tmp_path / "classes.txt"
    p.write_text("\n".join(names) + "\n")
    return load_classes(str(p))


def test_names():
    assert name_key("Kitchen_Cabinets") == name_key("kitchen cabinet")
    m = NameMatcher(["television", "chair", "tv stand"])
    assert m.match("Televisoin") is None          # two edits: not the same name
    assert m.match("televison") == "television"   # one edit in a long name
    assert m.match("Chairs") == "chair"
    assert m.match("chiar") is None               # short names must match exactly


def test_validator_split():
    text = '```json\n{"groups": {"Seating": ["Chairs", {"soft": ["sofa"]}], "x": ["ghost", "chair"]}}\n```'
    v = validate(text, ["chair", "sofa", "table"], {})
    assert v.grouped == {"Seating": ["chair", "sofa"]}
    assert v.invented == ["ghost"] and v.duplicates == ["chair"] and v.omitted == ["table"]


def test_garbage_is_an_answer_error():
    for text in ["", "sure, here are groups", "{oops}", '{"groups": {}}']:
        with pytest.raises(AnswerError):
            parse_answer(text)


def test_misbehaving_model_gives_valid_tree(tmp_path):
    cl = _classes(tmp_path, ["chair", "sofa", "stool", "table", "desk", "cup", "plate",
                             "bowl", "wall", "floor"])
    replies = [
        # level 1: renames (Chairs, Tables), invents (unicorn), nests, omits floor/void/bowl
        json.dumps({"groups": {"seating": ["Chairs", "sofa", "stool"],
                               "work surfaces": {"work": ["Tables", "desk"]},
                               "dishes": ["cup", "plate", "unicorn"], "structure": ["wall"]}}),
        "I could not do it",                                            # garbage
        json.dumps({"groups": {"Dishes": ["bowl"], "structure": ["floor"],
                               "void": ["void"]}}),                     # omitted ones back
        # level 2: five names -> two groups (ends: 2 <= theta)
        json.dumps({"furniture": ["seating", "work surfaces"], "stuff": ["dishes", "structure",
                                                                  "void"]}),
    ]
    model = Scripted(replies)
    builder = TreeBuilder(model, theta=2, max_rounds=4)
    top = builder.build(cl.labels())
    doc = tree_document("t", {}, top, cl)
    result = check_tree(doc, cl)
    assert result.errors == []
    assert result.summary == "ok: 3 levels, sizes 2+3+3=8, 11 classes"
    second = model.requests[2]
    assert second.round == 3 and set(second.names) == {"bowl", "floor", "void"}
    assert second.groups["dishes"] == ["cup", "plate"]          # groups so far sent back
    assert builder.stats.invented == 1 and builder.stats.garbage == 1


def test_cap_and_fallback(tmp_path):
    cl = _classes(tmp_path, ["armchair", "sofa", "teacup", "cup", "plate", "bookshelf"])
    model = Scripted([json.dumps({"seats": ["armchair", "sofa"], "dishes": ["plate", "cup"]})]
                     + ["nonsense"] * 2
                     + [json.dumps({"all": ["seats", "dishes"]})])
    builder = TreeBuilder(model, theta=1, max_rounds=3)
    top = builder.build(cl.labels())
    assert builder.stats.fallbacks == 3        # teacup, bookshelf, void after the cap
    doc = tree_document("t", {}, top, cl)
    assert check_tree(doc, cl).errors == []
    groups = {n["name"]: n["id"] for n in doc["nodes"] if n["level"] == 1}
    parent = {n["name"]: n["parent"] for n in doc["nodes"] if n["level"] == 2}
    assert parent["teacup"] == groups["dishes"]
    assert closest_group("teacup", {"seats": ["sofa"], "dishes": ["cup"]}) == "dishes"


def test_unique_names_and_chains(tmp_path):
    cl = _classes(tmp_path, ["table", "desk", "lamp", "cup"])
    model = Scripted([json.dumps({"table": ["table", "desk"], "lamp": ["lamp"],
                                  "cup": ["cup"], "void": ["void"]}),
                      json.dumps({"things": ["table group", "lamp", "cup", "void"]})])
    top = TreeBuilder(model, theta=1).build(cl.labels())
    doc = tree_document("t", {}, top, cl)
    assert check_tree(doc, cl).errors == []
    names = [n["name"] for n in doc["nodes"] if n["level"] == 1]
    assert "table group" in names and "lamp" in names      # renamed, and a chain kept


def test_no_grouping_is_an_error(tmp_path):
    cl = _classes(tmp_path, ["a1", "b2", "c3", "d4", "e5"])
    model = Scripted([lambda r: json.dumps({n: [n] for n in r.names})])
    with pytest.raises(BuildError, match="no grouping"):
        TreeBuilder(model).build(cl.labels())


def test_seeding_pads_leaves(tmp_path):
    cl = _classes(tmp_path, ["wall", "floor", "cup", "plate", "fork", "spoon", "knife", "bowl"])
    model = Scripted([
        json.dumps({"large": ["wall", "floor", "void"], "small": ["cup", "plate", "fork",
                                                                 "spoon", "knife", "bowl"],
                    "huge": ["cup"]}),
        json.dumps({"dishes": ["cup", "plate", "bowl"], "cutlery": ["fork", "spoon", "knife"]}),
    ])
    top = TreeBuilder(model).build(cl.labels(), seed="size")
    doc = tree_document("t", {}, top, cl)
    assert check_tree(doc, cl).errors == []
    assert doc["levels"] == [2, 3, 3]
    assert model.requests[0].task == "assign"
