"""Tree (ClassTree): the shipped tree files load, encode/decode round-trip every class."""
import os

import numpy as np
import pytest

import hierslam
from conftest import REPO

TREE = os.path.join(REPO, "data", "trees", "replica.json")


@pytest.mark.skipif(not os.path.exists(TREE), reason="data/trees/replica.json missing")
def test_shipped_tree_round_trips():
    t = hierslam.Tree.load(TREE)
    assert t.dims == sum(t.levels) and t.num_levels == len(t.levels) and t.num_classes > 1
    ids = np.array([c.id for c in t.classes])
    codes = t.encode(ids)
    assert codes.shape == (len(ids), t.dims) and codes.dtype == np.float32
    assert np.all(codes.sum(axis=1) == t.num_levels)  # one slot per level
    paths = t.decode(codes)
    assert paths.shape == (len(ids), t.num_levels)
    assert [t.leaf_class(int(p[-1])) for p in paths] == list(ids)
    assert list(paths[3]) == t.class_path(int(ids[3]))
    assert t.encode(int(ids[1])).shape == (t.dims,)
    with pytest.raises(hierslam.Error):
        t.encode(10**6)
    with pytest.raises(ValueError, match="h"):
        t.decode(np.zeros((2, t.dims + 1)))


@pytest.mark.skipif(not os.path.exists(TREE), reason="data/trees/replica.json missing")
def test_path_decoder_is_the_best_class_path():
    # The path decoder's class is the one whose code (its one-hot target) has the largest dot
    # product with h; greedy top down misses it on some of these embeddings.
    t = hierslam.Tree.load(TREE)
    ids = np.array([c.id for c in t.classes])
    codes = t.encode(ids)
    h = np.random.default_rng(3).normal(size=(400, t.dims)).astype(np.float32)
    best = ids[np.argmax(h @ codes.T, axis=1)]
    path = [t.leaf_class(int(p[-1])) for p in t.decode(h)]
    greedy = [t.leaf_class(int(p[-1])) for p in t.decode(h, decoder="greedy")]
    assert path == list(best)
    assert path == [t.leaf_class(int(p[-1])) for p in t.decode(h, decoder="path")]
    assert sum(g != b for g, b in zip(greedy, best)) > 0
    with pytest.raises(ValueError, match="choose path, path_head or greedy"):
        t.decode(h, decoder="viterbi")
    with pytest.raises(ValueError, match="needs F"):
        t.decode(h, decoder="path_head")


def test_flat_tree_and_bad_file(tmp_path):
    classes = hierslam.builtin_replica_classes()
    t = hierslam.Tree.flat(classes)
    assert t.num_levels == 1 and t.dims == len(classes)
    h = np.zeros((2, t.dims), np.float32)
    h[0, 5] = 1
    h[1, 7] = 1
    assert [t.leaf_class(int(p[0])) for p in t.decode(h)] == [classes[5].id, classes[7].id]
    bad = tmp_path / "t.json"
    bad.write_text("{}")
    with pytest.raises(hierslam.Error, match="t.json"):
        hierslam.Tree.load(str(bad))
