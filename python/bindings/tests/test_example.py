"""examples/slam_from_python.py runs on a tiny sequence and saves its figure without a display."""
import os
import subprocess
import sys

from conftest import REPO


def test_example_saves_the_figure(tmp_path):
    env = dict(os.environ)
    env.pop("DISPLAY", None)
    out = tmp_path / "ex"
    p = subprocess.run([sys.executable, os.path.join(REPO, "examples", "slam_from_python.py"),
                        "--out", str(out), "--frames", "4", "--width", "96", "--height", "72",
                        "--no-show"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       env=env, timeout=600)
    assert p.returncode == 0, p.stdout
    assert "ate_rmse_cm" in p.stdout
    try:
        import matplotlib  # noqa: F401
        assert (out / "slam_from_python.png").stat().st_size > 1000
    except ImportError:
        assert (out / "frame000000.png").exists()
