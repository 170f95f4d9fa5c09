"""The Ray engine on a local Ray instance (ray.init(num_cpus=2)): the same suite as the local
pool's, to the same table. Skips when Ray is not installed (scripts/suite_tests.sh installs it
into build/suite-venv)."""
import csv
import io
import json

import pytest

from conftest import suite_doc, table_without_timings, write_suite

ray = pytest.importorskip("ray", reason="Ray is not installed (pip install \"./python[ray]\")")

from hierslam_suite import RayEngine, load_suite, run_suite  # noqa: E402
from hierslam_suite.engines import ray_runtime_env  # noqa: E402


@pytest.fixture(scope="module")
def ray_instance():
    # The runtime env the engine gives its own ray.init: the package travels to the workers.
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, runtime_env=ray_runtime_env())
    yield
    ray.shutdown()


def test_ray_runs_the_same_suite_to_the_same_table(local_suite, workspace, hierslam_run, ray_instance):
    local_out, _ = local_suite
    suite = load_suite(write_suite(workspace, suite_doc(), "base.json"))
    out = workspace / "base-ray"
    engine = RayEngine(suite.resources, cpus=1, memory_mb=512, max_retries=1)
    log = io.StringIO()
    outcome = run_suite(suite, engine, hierslam_run, out=str(out), stream=log)
    assert outcome.exit_code == 0, log.getvalue()
    assert "8 to run on Ray tasks: 1 CPU(s), 512 MB each, max_retries 1" in log.getvalue()
    assert "[suite] 8/8 done" in log.getvalue()
    # The same table (bit-for-bit runs; only the wall times differ), the same metrics.
    assert table_without_timings(out / "results.md") == table_without_timings(local_out / "results.md")
    with open(out / "results.csv") as f, open(local_out / "results.csv") as g:
        ray_rows, local_rows = list(csv.DictReader(f)), list(csv.DictReader(g))
    assert [r["name"] for r in ray_rows] == [r["name"] for r in local_rows]
    for a, b in zip(ray_rows, local_rows):
        for key in ("ate_rmse_cm", "psnr_db", "ssim", "depth_l1_cm", "num_gaussians", "miou_pct"):
            assert a[key] == b[key], (a["name"], key)
    # Each run was a Ray task with one thread, its log and exit status in its folder.
    for r in ray_rows:
        with open(out / "runs" / r["name"] / "status.json") as f:
            status = json.load(f)
        assert status["exit_code"] == 0 and status["attempts"][0]["threads"] == 1

    # Re-running through Ray skips them all.
    log = io.StringIO()
    assert run_suite(suite, engine, hierslam_run, out=str(out), stream=log).exit_code == 0
    assert "8 done (skipped)" in log.getvalue() and "0 to run" in log.getvalue()


def test_ray_reports_a_broken_run(workspace, hierslam_run, ray_instance, tmp_path):
    doc = suite_doc(semantic=["none"], datasets=[{"kind": "replica", "data_root": "data", "sequences": ["room0"]}],
                    configs={"gn": "tiny.json", "broken": {"file": "tiny.json", "set": {"mapping": {"no_such_key": 1}}}})
    suite = load_suite(write_suite(workspace, doc, "ray-broken.json"))
    log = io.StringIO()
    outcome = run_suite(suite, RayEngine(suite.resources, cpus=1), hierslam_run, out=str(tmp_path / "o"), stream=log)
    assert outcome.exit_code == 1
    assert outcome.states == {"replica-room0.gn.none.cpu": "done", "replica-room0.broken.none.cpu": "failed"}
    assert "no_such_key" in log.getvalue()
