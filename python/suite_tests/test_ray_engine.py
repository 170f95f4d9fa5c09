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


def test_ray_stop_checkpoints_the_tasks_and_resume_continues(workspace, hierslam_run, ray_instance, tmp_path):
    """SIGTERM to the suite while Ray tasks run: they stop their hierslam_run (one SIGINT: a
    checkpoint, exit 130), queued ones never start; --resume continues through Ray."""
    import os
    import signal
    import threading
    import time

    doc = suite_doc(configs={"gn": "tiny.json"}, semantic=["hier"])  # 2 runs of a few seconds
    doc["configs"] = {"gn": {"file": "tiny.json", "set": {"mapping": {"iterations": 30}}}}
    suite = load_suite(write_suite(workspace, doc, "ray-stop.json"))
    out = tmp_path / "stop"

    def stop_when_running():
        end = time.monotonic() + 120
        while time.monotonic() < end:
            for name in os.listdir(out / "runs") if (out / "runs").exists() else []:
                try:
                    with open(out / "runs" / name / "status.json") as f:
                        status = json.load(f)
                except (OSError, ValueError):
                    continue
                if status["state"] == "running" and "pid" in status["attempts"][-1]:
                    os.kill(os.getpid(), signal.SIGTERM)
                    return
            time.sleep(0.02)

    watcher = threading.Thread(target=stop_when_running, daemon=True)
    watcher.start()
    log = io.StringIO()
    outcome = run_suite(suite, RayEngine(suite.resources, cpus=1), hierslam_run, out=str(out), stream=log)
    watcher.join()
    if all(s == "done" for s in outcome.states.values()):
        pytest.skip("the runs finished before the stop reached them (a loaded machine)")
    assert outcome.exit_code == 130, log.getvalue()
    assert "interrupted" in outcome.states.values(), outcome.states
    assert "stopped: runs in flight were checkpointed" in log.getvalue()
    log = io.StringIO()
    outcome = run_suite(suite, RayEngine(suite.resources, cpus=1), hierslam_run, out=str(out), resume=True, stream=log)
    assert outcome.exit_code == 0, log.getvalue()
    continued = 0
    for name in outcome.states:
        with open(out / "runs" / name / "status.json") as f:
            actions = [a["action"] for a in json.load(f)["attempts"]]
        assert actions[0] == "start" and actions[1:] in ([], ["resume"], ["restart"]), actions
        continued += len(actions) == 2
    assert continued >= 1  # the interrupted run(s), continued; a run never started just started
