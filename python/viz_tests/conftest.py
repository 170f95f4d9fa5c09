"""The viewer's tests (the python.viewer ctest, scripts/viewer_tests.sh): hierslam.viz on tiny
generated runs. They need the compiled hierslam package on PYTHONPATH and the Rerun SDK (the
`viewer` extra), and skip cleanly without it.

Before anything talks to Rerun, its usage analytics are turned off in a configuration folder
of the test session's own (XDG_CONFIG_HOME, HOME), so that nothing is sent and the user's
settings are not touched.
"""
import os
import shutil
import subprocess
import sys
import tempfile

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)

_home = tempfile.mkdtemp(prefix="hierslam-viewer-tests-")
os.environ["HOME"] = _home
os.environ["XDG_CONFIG_HOME"] = os.path.join(_home, "config")
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

try:
    import rerun  # noqa: F401
    HAVE_RERUN = True
except ImportError:
    HAVE_RERUN = False  # test_viewer.py skips itself

if HAVE_RERUN:
    subprocess.run([sys.executable, "-m", "rerun", "analytics", "disable"], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120)

TREE = os.path.join(REPO, "data", "trees", "replica.json")
CONFIG = os.path.join(REPO, "configs", "replica_fast.json")
FRAMES = 6


def pytest_sessionfinish(session, exitstatus):
    shutil.rmtree(_home, ignore_errors=True)


@pytest.fixture(scope="session")
def sequence(tmp_path_factory):
    """6 generated frames of 160x90 (tracked at 80x45 by replica_fast)."""
    import hierslam
    root = str(tmp_path_factory.mktemp("synth"))
    hierslam.write_synth_sequence(root, "room", frames=FRAMES, width=160, height=90, seed=1)
    return root, "room"


@pytest.fixture(scope="session")
def live_run(sequence, tmp_path_factory):
    """A hierarchical-semantics run watched live: (run folder, its .rrd, the metrics)."""
    import hierslam
    base = tmp_path_factory.mktemp("live")
    out, rrd = str(base / "run"), str(base / "live.rrd")
    ds = hierslam.open_dataset("replica", *sequence, downscale=0.5)
    config = hierslam.load_config(CONFIG)
    config.downscale = 1.0  # the dataset is opened at half size already
    metrics = hierslam.run_slam(ds, config, out, viewer="save:" + rrd, semantic_mode="hier", tree=TREE,
                                progress=False)
    return out, rrd, metrics
