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


@pytest.mark.skipif(not os.path.exists(TREE), reason="data/trees/replica.json missing")
def test_path_head_decoder_adds_the_heads_logits_at_the_leaves():
    # path_head: the class path maximising sum_l h_l[code_l] + z_k with z = W h + b, which is
    # argmax_k (codes @ h + z)_k: the C++ decoder (ClassTree::decode_path) against that.
    t = hierslam.Tree.load(TREE)
    ids = np.array([c.id for c in t.classes])
    codes = t.encode(ids)
    rng = np.random.default_rng(4)
    h = rng.normal(size=(300, t.dims)).astype(np.float32)
    w = rng.normal(size=(t.num_classes, t.dims)).astype(np.float32)
    b = rng.normal(size=t.num_classes).astype(np.float32)
    head = hierslam.LinearHead(w, b)
    assert (head.dims, head.classes) == (t.dims, t.num_classes)
    assert np.array_equal(head.weights, w) and np.array_equal(head.bias, b)
    expected = ids[np.argmax(h @ codes.T + h @ w.T + b, axis=1)]
    decoded = t.decode(h, "path_head", head=head)
    assert decoded.shape == (300, t.num_levels)
    assert [t.leaf_class(int(p[-1])) for p in decoded] == list(expected)
    # The whole path is the class's path (every level from the one path).
    assert all(list(p) == t.class_path(int(k)) for p, k in zip(decoded, expected))
    # A strong enough bias picks its class everywhere; without the head it does not.
    b2 = np.zeros(t.num_classes, np.float32)
    b2[7] = 1e4
    forced = t.decode(h, "path_head", head=hierslam.LinearHead(np.zeros_like(w), b2))
    assert {t.leaf_class(int(p[-1])) for p in forced} == {int(ids[7])}
    assert len({t.leaf_class(int(p[-1])) for p in t.decode(h, "path")}) > 1
    # Images (H, W, D) decode the same per pixel.
    img = h[:12].reshape(3, 4, t.dims)
    assert np.array_equal(t.decode(img, "path_head", head=head).reshape(12, -1), decoded[:12])


def test_linear_head_and_decode_refuse_mismatches():
    t = hierslam.Tree.flat(hierslam.builtin_replica_classes())
    k, d = t.num_classes, t.dims
    with pytest.raises(ValueError, match=r"head: F maps 3 channels to %d classes" % k):
        t.decode(np.zeros((1, d), np.float32), "path_head",
                 head=hierslam.LinearHead(np.zeros((k, 3), np.float32), np.zeros(k, np.float32)))
    with pytest.raises(ValueError, match=r"LinearHead: bias: expected shape \(K,\)"):
        hierslam.LinearHead(np.zeros((k, d)), np.zeros(k + 1))
    with pytest.raises(ValueError, match=r"LinearHead: weights: expected shape \(K, D\)"):
        hierslam.LinearHead(np.zeros(k), np.zeros(k))
    with pytest.raises(TypeError, match="LinearHead: weights: expected float32 or float64"):
        hierslam.LinearHead(np.zeros((k, d), np.int32), np.zeros(k))
    with pytest.raises(TypeError):
        t.decode(np.zeros((1, d), np.float32), "path_head", head="F")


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
