"""Shared fixtures: hierslam_run and hierslam_synth of a build, tiny generated sequences, a tiny
config, and helpers that write suite files and run the command.

The binaries: $HIERSLAM_RUN (ctest sets it; hierslam_synth is taken beside it), else
<repo>/build/bin. Without them every test that runs something skips."""
import json
import os
import subprocess
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
SRC = os.path.join(REPO, "python", "src")
sys.path.insert(0, SRC)

# Small enough for seconds per suite: 6 frames of 160x90, a few iterations.
TINY_CONFIG = {
    "tracking": {"optimizer": "gn", "align": True, "align_iterations": 2, "iterations": 1, "pixel_stride": 4},
    "mapping": {"iterations": 4, "map_every": 3, "keyframe_every": 3, "window": 4, "first_frame_iterations": 5},
    "data": {"downscale": 1.0, "eval_every": 3},
}


def _binaries():
    run = os.environ.get("HIERSLAM_RUN") or os.path.join(REPO, "build", "bin", "hierslam_run")
    synth = os.path.join(os.path.dirname(run), "hierslam_synth")
    if os.access(run, os.X_OK) and os.access(synth, os.X_OK):
        return os.path.abspath(run), os.path.abspath(synth)
    return None


@pytest.fixture(scope="session")
def binaries():
    b = _binaries()
    if b is None:
        pytest.skip("hierslam_run / hierslam_synth not built (set HIERSLAM_RUN or build build/)")
    return b


@pytest.fixture(scope="session")
def hierslam_run(binaries):
    return binaries[0]


@pytest.fixture(scope="session")
def workspace(tmp_path_factory, binaries):
    """A folder with data/room0, data/room1 (generated), tiny.json and the repository's tree."""
    root = tmp_path_factory.mktemp("suite")
    for seq, seed in (("room0", 1), ("room1", 2)):
        subprocess.run([binaries[1], "--out", str(root / "data"), "--seq", seq, "--frames", "6",
                        "--width", "160", "--height", "90", "--seed", str(seed), "--quiet"],
                       check=True, stdout=subprocess.DEVNULL)
    (root / "tiny.json").write_text(json.dumps(TINY_CONFIG))
    return root


def suite_doc(**overrides):
    """The tests' base suite: 2 sequences x 2 configs (two trackers) x none/hier = 8 runs."""
    doc = {
        "name": "tiny",
        "datasets": [{"kind": "replica", "data_root": "data", "sequences": ["room0", "room1"]}],
        "configs": {"gn": "tiny.json",
                    "adam": {"file": "tiny.json", "set": {"tracking": {"optimizer": "adam", "iterations": 3}}}},
        "semantic": ["none", "hier"],
        "trees": {"replica": os.path.join(REPO, "data", "trees", "replica.json")},
    }
    doc.update(overrides)
    return doc


def write_suite(folder, doc, name="suite.json"):
    path = os.path.join(str(folder), name)
    with open(path, "w") as f:
        json.dump(doc, f)
    return path


def suite_command(suite_path, out, hierslam_run, *args):
    return [sys.executable, "-m", "hierslam_suite", suite_path, "--out", str(out), "--bin", hierslam_run,
            "--jobs", "1", "--threads", "1", *args]


def run_cli(args, check_rc=None, timeout=240):
    env = dict(os.environ, PYTHONPATH=SRC, OMP_WAIT_POLICY="PASSIVE", PYTHONDONTWRITEBYTECODE="1")
    p = subprocess.run(args, capture_output=True, text=True, env=env, timeout=timeout)
    if check_rc is not None:
        assert p.returncode == check_rc, f"exit {p.returncode}\nstdout:\n{p.stdout}\nstderr:\n{p.stderr}"
    return p


def read_status(out, name):
    with open(os.path.join(str(out), "runs", name, "status.json")) as f:
        return json.load(f)


@pytest.fixture(scope="session")
def local_suite(workspace, hierslam_run):
    """The base suite run once through the local pool (2 jobs x 1 thread): (out, completed process)."""
    path = write_suite(workspace, suite_doc(), "base.json")
    out = workspace / "base-local"
    cmd = suite_command(path, out, hierslam_run)
    cmd[cmd.index("--jobs") + 1] = "2"
    return out, run_cli(cmd, check_rc=0)


def table_without_timings(results_md):
    """results.md without its s/frame column (wall time differs between runs; the rest may not)."""
    lines = []
    for line in open(results_md).read().splitlines():
        if line.startswith("|"):
            cells = line.split("|")
            del cells[-3]  # ..., s/frame, runs done, ""
            line = "|".join(cells)
        lines.append(line)
    return "\n".join(lines)
