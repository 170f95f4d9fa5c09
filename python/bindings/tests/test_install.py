"""The package installs into a fresh virtual environment with the README's command
(python3 -m venv + pip install ./python), and both packages work from there.

Slow (the C++ layers are compiled: ~4 min on 2 cores the first time); skipped with
HIERSLAM_SKIP_INSTALL_TEST=1. HIERSLAM_PIP_BUILD_DIR (set by ctest to <build>/pip-build)
keeps scikit-build-core's build folder between runs, so later runs only relink. pip fetches
the build requirements (scikit-build-core, pybind11) and numpy from PyPI.
"""
import os
import subprocess
import sys
import textwrap

import pytest

from conftest import REPO

pytestmark = pytest.mark.skipif(os.environ.get("HIERSLAM_SKIP_INSTALL_TEST") == "1",
                                reason="HIERSLAM_SKIP_INSTALL_TEST=1")


def run(cmd, **kw):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env, **kw)
    assert p.returncode == 0, f"{' '.join(cmd)} failed:\n{p.stdout[-6000:]}"
    return p.stdout


def test_pip_install_into_fresh_venv(tmp_path):
    venv = tmp_path / "venv"
    run([sys.executable, "-m", "venv", str(venv)])
    py = str(venv / "bin" / "python")
    cmd = [py, "-m", "pip", "install", "--disable-pip-version-check", "-q", os.path.join(REPO, "python")]
    build_dir = os.environ.get("HIERSLAM_PIP_BUILD_DIR")
    if build_dir:
        cmd += [f"--config-settings=build-dir={build_dir}"]
    run(cmd, cwd=str(tmp_path))
    check = textwrap.dedent("""
        import numpy as np, hierslam, hierslam_tree, hierslam._core
        assert "site-packages" in hierslam.__file__ and "site-packages" in hierslam_tree.__file__
        out = hierslam.render(np.array([[0.0, 0.0, 2.0]]), [-2.0], [[1.0, 0.0, 0.0]], [2.0],
                              intrinsics=(10.0, 10.0, 4.0, 4.0), width=9, height=9,
                              world_to_camera=np.eye(4))
        assert out["color"].shape == (9, 9, 3) and out["color"][4, 4, 0] > 0.5
        try:
            hierslam.load_map_ply("missing.ply")
            raise AssertionError("load_map_ply('missing.ply') raised nothing")
        except hierslam.Error as e:
            assert "missing.ply" in str(e)
        import importlib.resources as res
        for package in ("hierslam", "hierslam_tree", "hierslam_suite"):  # PEP 561 markers for type checkers
            assert (res.files(package) / "py.typed").is_file(), package
        assert (res.files("hierslam") / "viz" / "cli.py").is_file()  # the viewer, without its extra
        print("ok")
    """)
    assert "ok" in run([py, "-c", check], cwd=str(tmp_path))
    assert "hierslam-tree" in run([str(venv / "bin" / "hierslam-tree"), "--help"], cwd=str(tmp_path))
    assert "hierslam-suite" in run([str(venv / "bin" / "hierslam-suite"), "--help"], cwd=str(tmp_path))
    # hierslam-view without the viewer extra: a message naming it, not a traceback.
    view = subprocess.run([str(venv / "bin" / "hierslam-view"), "--help"], stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, cwd=str(tmp_path))
    assert view.returncode == 2 and '[viewer]' in view.stdout and "Traceback" not in view.stdout, view.stdout
