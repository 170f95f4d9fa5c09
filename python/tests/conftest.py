"""Shared helpers: the package from source, the real class lists when present."""
import os
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(REPO, "python", "src"))


def shared_labels():
    """The folder of real class lists (HIERSLAM_SHARED_DATA or ../shared/data), or None."""
    root = os.environ.get("HIERSLAM_SHARED_DATA") or os.path.join(REPO, "..", "shared", "data")
    path = os.path.join(root, "labels")
    return path if os.path.isdir(path) else None


@pytest.fixture
def labels_dir():
    path = shared_labels()
    if path is None:
        pytest.skip("real class lists not found (set HIERSLAM_SHARED_DATA)")
    return path


def wordnet_available():
    d = os.environ.get("HIERSLAM_WORDNET_DIR") or "/usr/share/wordnet"
    return os.path.isfile(os.path.join(d, "data.noun"))


needs_wordnet = pytest.mark.skipif(not wordnet_available(),
                                   reason="WordNet database missing (apt-get install wordnet-base)")
