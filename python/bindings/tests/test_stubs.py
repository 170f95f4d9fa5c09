"""The type stubs cover the module: every public name and method of hierslam._core is in
_core.pyi, every name of hierslam is in __init__.pyi, and everything public has a docstring."""
import ast
import inspect
import os

import hierslam
import hierslam._core as core

STUBS = os.path.dirname(hierslam.__file__)


def stub_names(path):
    tree = ast.parse(open(path, encoding="utf-8").read())
    top, members = set(), {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            top.add(node.name)
        if isinstance(node, ast.ClassDef):
            members[node.name] = {n.name for n in node.body if isinstance(n, ast.FunctionDef)} | {
                n.target.id for n in node.body if isinstance(n, ast.AnnAssign)}
        if isinstance(node, ast.ImportFrom):
            top |= {a.asname or a.name for a in node.names}
    return top, members


def public(obj):
    return [n for n in dir(obj) if not n.startswith("_")]


def test_core_stub_is_complete():
    top, members = stub_names(os.path.join(STUBS, "_core.pyi"))
    missing = [n for n in public(core) if n not in top]
    assert not missing, missing
    for name in public(core):
        obj = getattr(core, name)
        if inspect.isclass(obj) and name != "Error":
            gaps = [m for m in public(obj) if m not in members.get(name, set())]
            assert not gaps, (name, gaps)


def test_package_stub_is_complete():
    top, _ = stub_names(os.path.join(STUBS, "__init__.pyi"))
    missing = [n for n in hierslam.__all__ if n not in top]
    assert not missing, missing


def test_docstrings():
    for name in public(core):
        obj = getattr(core, name)
        assert (obj.__doc__ or "").strip(), name
        if inspect.isclass(obj):
            for m in public(obj):
                attr = getattr(obj, m)
                if callable(attr) or isinstance(attr, property):
                    assert (attr.__doc__ or "").strip(), f"{name}.{m}"
    assert hierslam.load_config.__doc__ and hierslam.__doc__
