"""The ``hierslam-tree`` command: build, check and show class trees.

    hierslam-tree build --classes FILE --backend {openai,wordnet,replay} --out TREE
                        [--theta 4] [--max-rounds N] [--replay FILE]
                        [--seed-top {function,shape,size}] [--hold N]
                        [--branching B] [--name NAME]
    hierslam-tree check TREE --classes FILE
    hierslam-tree show TREE [--png FILE]

``build`` with ``--backend openai`` records every exchange in a transcript
(``--replay FILE``, default ``TREE`` with ``.transcript.json``); ``--backend
replay --replay FILE`` rebuilds the same tree offline, byte for byte.
Exit status: 0 ok, 1 a check failed, 2 bad input or a failed build.
"""
from __future__ import annotations

import argparse
import logging
import os
import sys

from . import __version__
from .backends import BackendError, Recorder, ReplayBackend, make_backend
from .builder import SEEDS, BuildError, TreeBuilder
from .inputs import InputError, load_classes
from .render import png_picture, text_view
from .treefile import TreeFileError, check_tree, dumps, load_tree, tree_document
from .wordnet import WordNetError


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="hierslam-tree", description=__doc__.split("\n\n")[0])
    p.add_argument("--version", action="version", version=f"hierslam-tree {__version__}")
    p.add_argument("-v", "--verbose", action="store_true", help="log every round")
    sub = p.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build", help="build a tree from a class list")
    b.add_argument("--classes", required=True,
                   help="plain list, Replica info_semantic.json or ScanNet labels .tsv")
    b.add_argument("--backend", required=True, choices=["openai", "wordnet", "replay"])
    b.add_argument("--out", required=True, help="tree file to write")
    b.add_argument("--theta", type=int, default=4,
                   help="stop when a level has at most this many nodes (default 4)")
    b.add_argument("--max-rounds", type=int, default=5,
                   help="asks per level before leftovers go to the closest group (default 5)")
    b.add_argument("--replay", metavar="FILE",
                   help="transcript to replay (replay) or to record (openai)")
    b.add_argument("--seed-top", choices=sorted(SEEDS),
                   help="seed the top level with fixed groups: geometric (size, shape) or "
                        "where things stand, then what they are for (function)")
    b.add_argument("--hold", type=int, default=0, metavar="N",
                   help="--seed-top function: the household objects stay one node for N "
                        "more levels before their function categories (default 0)")
    b.add_argument("--branching", type=int, default=6,
                   help="wordnet backend: most children per group (default 6)")
    b.add_argument("--name", help="tree name (default: the output file's stem)")
    c = sub.add_parser("check", help="check a tree file against its class list")
    c.add_argument("tree")
    c.add_argument("--classes", required=True)
    s = sub.add_parser("show", help="print a tree; optionally draw it")
    s.add_argument("tree")
    s.add_argument("--png", metavar="FILE", help="also write a PNG picture")
    return p


def _build(a) -> int:
    classes = load_classes(a.classes)
    backend = make_backend(a.backend, classes, a.replay, a.branching)
    source_backend = a.backend
    if isinstance(backend, ReplayBackend):
        source_backend = backend.recorded_backend
    elif a.backend == "openai":
        backend = Recorder(backend, a.replay or os.path.splitext(a.out)[0] + ".transcript.json")
    builder = TreeBuilder(backend, theta=a.theta, max_rounds=a.max_rounds)
    top = builder.build(classes.labels(), seed=a.seed_top, hold=a.hold)
    source = {"tool": "hierslam-tree", "backend": source_backend, **backend.describe(),
              "classes": classes.source, "theta": a.theta, "max_rounds": a.max_rounds}
    if a.seed_top:
        source["seed_top"] = a.seed_top
    if a.hold:
        source["hold"] = a.hold
    name = a.name or os.path.splitext(os.path.basename(a.out))[0]
    doc = tree_document(name, source, top, classes)
    result = check_tree(doc, classes)
    if result.errors:                     # the builder's own bug, never the model's
        raise BuildError("built tree fails its check: " + "; ".join(result.errors[:5]))
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    with open(a.out, "w", encoding="utf-8", newline="\n") as f:
        f.write(dumps(doc))
    st = builder.stats
    print(f"asks {st.asks}, invented {st.invented}, omitted {st.omitted}, "
          f"fallbacks {st.fallbacks}, unusable answers {st.garbage}")
    if isinstance(backend, Recorder):
        print(f"transcript: {backend.path}")
    print(f"wrote {a.out}: {result.summary[4:]}")
    return 0


def _check(a) -> int:
    doc = load_tree(a.tree)
    result = check_tree(doc, load_classes(a.classes))
    for e in result.errors:
        print(f"{a.tree}: {e}")
    if result.errors:
        print(f"failed: {len(result.errors)} problems")
        return 1
    print(result.summary)
    return 0


def _show(a) -> int:
    doc = load_tree(a.tree)
    sys.stdout.write(text_view(doc))
    if a.png:
        with open(a.png, "wb") as f:
            f.write(png_picture(doc))
        print(f"wrote {a.png}")
    return 0


def main(argv: list[str] | None = None) -> int:
    a = _parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if a.verbose else logging.WARNING,
                        format="hierslam-tree: %(message)s")
    try:
        return {"build": _build, "check": _check, "show": _show}[a.command](a)
    except (InputError, TreeFileError, BackendError, BuildError, WordNetError) as e:
        print(f"hierslam-tree: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
