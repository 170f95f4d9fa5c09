"""hierslam-suite through the local pool on tiny generated runs: the table, restarts, broken runs,
bad suite files, compare."""
import csv
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from conftest import (REPO, SRC, read_status, run_cli, suite_command, suite_doc,
                      write_suite)

from hierslam_suite.engines import split_threads
from hierslam_suite.results import TABLE_METRICS
from hierslam_suite.runs import expand_runs
from hierslam_suite.schema import load_suite, parse_suite

RUN_NAMES = [
    "replica-room0.gn.none.cpu", "replica-room0.gn.hier-replica.cpu",
    "replica-room0.adam.none.cpu", "replica-room0.adam.hier-replica.cpu",
    "replica-room1.gn.none.cpu", "replica-room1.gn.hier-replica.cpu",
    "replica-room1.adam.none.cpu", "replica-room1.adam.hier-replica.cpu",
]


@pytest.mark.parametrize("name, runs", [("replica_table.json", 144), ("synth_small.json", None)])
def test_shipped_suites_parse(tmp_path, name, runs):
    # The suite files in configs/suites/: every key valid, their configs and trees found beside
    # them. Their data folders are stood in for by empty sequence folders (the check reads no
    # frame), so that no dataset download is needed.
    path = os.path.join(REPO, "configs", "suites", name)
    with open(path) as f:
        doc = json.load(f)
    for i, entry in enumerate(doc["datasets"]):
        root = tmp_path / f"data{i}"
        for seq in entry["sequences"]:
            (root / seq).mkdir(parents=True)
        entry["data_root"] = str(root)
    suite = parse_suite(doc, path)
    expanded = expand_runs(suite)
    assert len({r.name for r in expanded}) == len(expanded)
    if runs is not None:  # the count its description gives
        assert len(expanded) == runs and f"({runs} runs)" in doc["description"]


def test_product_names_every_run(workspace, binaries):
    suite = load_suite(write_suite(workspace, suite_doc(seeds=[0, 3]), "seeds.json"))
    names = [r.name for r in expand_runs(suite)]
    assert len(names) == 16 and len(set(names)) == 16
    assert "replica-room1.adam.hier-replica.cpu.seed3" in names


def test_table_holds_every_run(local_suite):
    out, p = local_suite
    assert "[suite] 8/8 done" in p.stdout and "8 runs: 8 done" in p.stdout
    with open(out / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert sorted(r["name"] for r in rows) == sorted(RUN_NAMES)
    for r in rows:
        assert r["state"] == "done" and r["exit_code"] == "0"
        with open(out / "runs" / r["name"] / "out" / "metrics.json") as f:
            metrics = json.load(f)
        for key, value in metrics.items():  # every metrics.json key, with its value
            column = f"metrics.{key}" if key in ("backend", "tree") else key
            if isinstance(value, float):
                assert float(r[column]) == value, (r["name"], key)
            elif isinstance(value, list):
                assert json.loads(r[column]) == value
            else:
                assert r[column] == str(value)
        assert (r["tracking_optimizer"] == "adam") == (r["config"] == "adam")  # the "set" reached the run
        assert ("miou_pct" in metrics) == (r["semantic"] == "hier")
    md = open(out / "results.md").read()
    for config in ("gn", "adam"):
        for mode in ("none", "hier (tree replica)"):
            assert f"## replica: config {config}, semantic {mode}, backend cpu" in md
    assert md.count("| **average** |") == 4
    assert md.count("| room0 |") == 4 and md.count("| room1 |") == 4
    for _, heading, _, _ in TABLE_METRICS:
        assert heading in md
    # The average row is the mean of the sequences' values (PSNR of gn/none, to the table's 2 decimals).
    psnr = [float(r["psnr_db"]) for r in rows if r["config"] == "gn" and r["semantic"] == "none"]
    section = md.split("## replica: config gn, semantic none")[1].split("##")[0]
    avg_row = [ln for ln in section.splitlines() if ln.startswith("| **average**")][0]
    assert f"{sum(psnr) / 2:.2f}" == avg_row.split("|")[4].strip()
    # Every run's exit status and log stay in its folder.
    status = read_status(out, RUN_NAMES[1])
    assert status["exit_code"] == 0 and status["attempts"][0]["command"][1:3] == ["--dataset", "replica"]
    assert "hierslam_run: replica" in open(out / "runs" / RUN_NAMES[1] / "log.txt").read()


def test_plots_or_the_reason(local_suite):
    out, p = local_suite
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        assert "plots skipped: matplotlib is not installed" in p.stdout
        assert not (out / "plots").exists()
        return
    for key, *_ in TABLE_METRICS:
        png = out / "plots" / f"{key}.png"
        assert png.stat().st_size > 1000 and png.read_bytes()[:4] == b"\x89PNG"


def test_rerun_skips_finished_runs(local_suite, workspace, hierslam_run, tmp_path):
    out, _ = local_suite
    mtimes = {n: os.path.getmtime(out / "runs" / n / "out" / "metrics.json") for n in RUN_NAMES}
    p = run_cli(suite_command(str(workspace / "base.json"), out, hierslam_run), check_rc=0)
    assert "8 done (skipped)" in p.stdout and "0 to run" in p.stdout
    assert mtimes == {n: os.path.getmtime(out / "runs" / n / "out" / "metrics.json") for n in RUN_NAMES}
    assert all(len(read_status(out, n)["attempts"]) == 1 for n in RUN_NAMES)


def _wait_for(predicate, timeout=60.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(0.01)
    raise AssertionError("timed out")


def _states(out, names):
    states = {}
    for n in names:
        try:
            states[n] = read_status(out, n)["state"]
        except (OSError, ValueError):
            states[n] = "new"
    return states


def _gone(pid):
    """The process has exited (no longer there, or a zombie: its parent, the killed suite, is gone)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] == "Z"
    except OSError:
        return True


def _running_with_pid(out, names):
    for n in names:
        try:
            status = read_status(out, n)
        except (OSError, ValueError):
            continue
        if status["state"] == "running" and "pid" in status["attempts"][-1]:
            return n
    return None


def test_killed_suite_continues_where_it_stopped(workspace, hierslam_run, tmp_path):
    doc = suite_doc(configs={"gn": "tiny.json"}, semantic=["none", "hier"])  # 4 runs
    path = write_suite(workspace, doc, "kill.json")
    out = tmp_path / "kill"
    names = [r.name for r in expand_runs(load_suite(path))]
    env = dict(os.environ, PYTHONPATH=SRC, OMP_WAIT_POLICY="PASSIVE", PYTHONDONTWRITEBYTECODE="1")
    proc = subprocess.Popen(suite_command(path, out, hierslam_run), env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        # Kill it (SIGKILL: no chance to clean up) while a run is in flight after one finished.
        _wait_for(lambda: list(_states(out, names).values()).count("done") >= 1 and _running_with_pid(out, names))
        proc.kill()
    finally:
        proc.wait()
    before = _states(out, names)
    finished = [n for n, s in before.items() if s == "done"]
    in_flight = [n for n, s in before.items() if s == "running"]
    assert finished and len(in_flight) == 1
    # Its hierslam_run got SIGTERM when the suite died (it stops within an iteration).
    pid = read_status(out, in_flight[0])["attempts"][-1]["pid"]
    _wait_for(lambda: _gone(pid))
    mtimes = {n: os.path.getmtime(out / "runs" / n / "out" / "metrics.json") for n in finished}

    # Without --resume: the interrupted run is reported and left; the runs not started run.
    p = run_cli(suite_command(path, out, hierslam_run), check_rc=1)
    assert "1 interrupted (skipped; --resume continues them)" in p.stdout
    assert f"interrupted {in_flight[0]}" in p.stdout
    after = _states(out, names)
    assert after[in_flight[0]] == "running"  # untouched
    assert all(s == "done" for n, s in after.items() if n != in_flight[0])

    # With --resume: it continues (from its checkpoint when it had written one) and finishes.
    p = run_cli(suite_command(path, out, hierslam_run, "--resume"), check_rc=0)
    assert "1 to run" in p.stdout and "4 runs: 4 done" in p.stdout
    status = read_status(out, in_flight[0])
    assert len(status["attempts"]) == 2 and status["attempts"][1]["action"] in ("resume", "restart")
    if status["attempts"][1]["action"] == "resume":
        assert status["attempts"][1]["command"][1] == "--resume"
    for n in finished:  # never repeated
        assert len(read_status(out, n)["attempts"]) == 1
        assert os.path.getmtime(out / "runs" / n / "out" / "metrics.json") == mtimes[n]
    with open(out / "results.csv") as f:
        assert [r["state"] for r in csv.DictReader(f)] == ["done"] * 4


def test_interrupted_suite_checkpoints_and_resumes(workspace, hierslam_run, tmp_path):
    """SIGTERM to the suite (a scheduler stopping it): the run in flight is stopped with one
    SIGINT, recorded as interrupted, and --resume continues it."""
    doc = suite_doc(configs={"gn": "tiny.json"}, semantic=["hier"], datasets=[
        {"kind": "replica", "data_root": "data", "sequences": ["room0"]}])
    path = write_suite(workspace, doc, "term.json")
    out = tmp_path / "term"
    name = "replica-room0.gn.hier-replica.cpu"
    env = dict(os.environ, PYTHONPATH=SRC, OMP_WAIT_POLICY="PASSIVE", PYTHONDONTWRITEBYTECODE="1")
    proc = subprocess.Popen(suite_command(path, out, hierslam_run), env=env, stdout=subprocess.PIPE, text=True)
    # Once hierslam_run has written its first frame (the map seeded), stop the suite.
    _wait_for(lambda: os.path.exists(out / "runs" / name / "out" / "frames.jsonl")
              and os.path.getsize(out / "runs" / name / "out" / "frames.jsonl") > 0)
    proc.send_signal(signal.SIGTERM)
    stdout, _ = proc.communicate(timeout=60)
    status = read_status(out, name)
    if status["state"] == "done":
        pytest.skip("the run finished before the signal reached it (a loaded machine)")
    assert proc.returncode == 130, stdout
    assert status["state"] == "interrupted" and status["exit_code"] == 130
    assert "stopped: runs in flight were checkpointed" in stdout
    assert os.path.isfile(out / "runs" / name / "out" / "checkpoints" / "latest.bin")
    assert os.path.isfile(out / "results.csv")  # a suite that stops keeps what it wrote
    p = run_cli(suite_command(path, out, hierslam_run, "--resume"), check_rc=0)
    status = read_status(out, name)
    assert status["state"] == "done" and status["attempts"][1]["command"][1] == "--resume"


def test_broken_run_is_reported_and_others_go_on(workspace, hierslam_run, tmp_path):
    doc = suite_doc(semantic=["none"], configs={
        "gn": "tiny.json",
        "broken": {"file": "tiny.json", "set": {"tracking": {"no_such_key": 1}}}})
    path = write_suite(workspace, doc, "broken.json")
    out = tmp_path / "broken"
    p = run_cli(suite_command(path, out, hierslam_run), check_rc=1)
    assert "4 runs: 2 done, 2 failed" in p.stdout
    assert "failed      replica-room0.broken.none.cpu" in p.stdout
    assert "no_such_key" in p.stdout  # the run's own error, from its log
    assert f"log: {out}/runs/replica-room0.broken.none.cpu/log.txt" in p.stdout
    status = read_status(out, "replica-room1.broken.none.cpu")
    assert status["state"] == "failed" and status["exit_code"] not in (0, None)
    assert "no_such_key" in open(out / "runs" / "replica-room1.broken.none.cpu" / "log.txt").read()
    with open(out / "results.csv") as f:
        states = {r["name"]: r["state"] for r in csv.DictReader(f)}
    assert states == {"replica-room0.gn.none.cpu": "done", "replica-room0.broken.none.cpu": "failed",
                      "replica-room1.gn.none.cpu": "done", "replica-room1.broken.none.cpu": "failed"}
    assert "## Runs not done" in open(out / "results.md").read()

    # Failed runs are not run again without --retry-failed, and are with it.
    p = run_cli(suite_command(path, out, hierslam_run), check_rc=1)
    assert "0 to run" in p.stdout
    assert len(read_status(out, "replica-room1.broken.none.cpu")["attempts"]) == 1
    p = run_cli(suite_command(path, out, hierslam_run, "--retry-failed"), check_rc=1)
    assert "2 to run" in p.stdout
    assert len(read_status(out, "replica-room1.broken.none.cpu")["attempts"]) == 2
    assert len(read_status(out, "replica-room1.gn.none.cpu")["attempts"]) == 1

    # A done run whose metrics.json was damaged is failed, naming the file; --retry-failed redoes it.
    metrics = out / "runs" / "replica-room0.gn.none.cpu" / "out" / "metrics.json"
    metrics.write_text('{"ate_rmse_cm": 1.0,')
    p = run_cli(suite_command(path, out, hierslam_run), check_rc=1)
    assert f"{metrics}: corrupt" in p.stdout
    assert "Traceback" not in p.stdout + p.stderr
    metrics.unlink()
    p = run_cli(suite_command(path, out, hierslam_run), check_rc=1)
    assert f"{metrics}: missing" in p.stdout
    run_cli(suite_command(path, out, hierslam_run, "--retry-failed"), check_rc=1)
    assert json.loads(metrics.read_text())["frames"] == 6.0


def test_a_run_that_crashes(workspace, tmp_path):
    """A hierslam_run that dies of a signal (here a stand-in that segfaults) is a failed run."""
    fake = tmp_path / "crashing_run"
    fake.write_text("#!/bin/sh\necho 'about to crash'\nkill -SEGV $$\n")
    fake.chmod(0o755)
    path = write_suite(workspace, suite_doc(configs={"gn": "tiny.json"}, semantic=["none"]), "crash.json")
    out = tmp_path / "crash"
    p = run_cli(suite_command(path, out, str(fake)), check_rc=1)
    assert "killed by signal 11" in p.stdout
    assert read_status(out, "replica-room0.gn.none.cpu")["exit_code"] == -11


BAD_SUITES = [
    ({"sed": 1}, "sed: unknown key"),
    ({"seeds": "1"}, "seeds: must be a non-empty list of integers, got a string"),
    ({"seeds": [1, "2"]}, "seeds[1]: must be an integer, got a string"),
    ({"semantic": ["none", "tree"]}, "semantic[1]: 'tree' is not one of none, flat, hier"),
    ({"configs": {"gn": "missing.json"}}, "configs.gn: "),
    ({"configs": {"gn": {"file": "tiny.json", "set": []}}}, "configs.gn.set: must be an object, got a list"),
    ({"configs": {"gn": {"path": "tiny.json"}}}, "configs.gn.path: unknown key"),
    ({"datasets": [{"kind": "replica", "data_root": "data", "sequences": ["room9"]}]},
     "datasets[0].sequences[0]: sequence 'room9' not found"),
    ({"datasets": [{"kind": "kitti", "data_root": "data", "sequences": ["room0"]}]}, "datasets[0].kind: 'kitti'"),
    ({"datasets": [{"kind": "replica", "sequences": ["room0"]}]}, "datasets[0].data_root: missing"),
    ({"trees": {}, "semantic": ["hier"]}, "trees: missing"),
    ({"backends": ["cuda"]}, "backends[0]: 'cuda'"),
    ({"runs": [{"dataset": "replica", "sequence": "room0", "config": "fast"}]}, "runs[0].config: 'fast'"),
    ({"runs": [{"sequence": "room0"}]}, "runs[0].config: missing"),
    ({"name": "a b"}, "name: 'a b' may hold only"),
]


@pytest.mark.parametrize("change,message", BAD_SUITES, ids=[m.split(":")[0] for _, m in BAD_SUITES])
def test_bad_suite_file_names_the_key(workspace, change, message):
    path = write_suite(workspace, suite_doc(**change), "bad.json")
    p = run_cli(suite_command(path, workspace / "bad-out", "/bin/true"), check_rc=2)
    assert p.stderr.startswith(f"hierslam-suite: {path}: ")
    assert message in p.stderr
    assert "Traceback" not in p.stderr


def test_bad_suite_file_itself(workspace, tmp_path):
    broken = tmp_path / "broken.json"
    broken.write_text('{"name": "x",\n "datasets": [')
    p = run_cli(suite_command(str(broken), tmp_path / "o", "/bin/true"), check_rc=2)
    assert f"{broken}: not valid JSON (line 2" in p.stderr
    p = run_cli(suite_command(str(tmp_path / "none.json"), tmp_path / "o", "/bin/true"), check_rc=2)
    assert f"{tmp_path / 'none.json'}: cannot read the suite file" in p.stderr
    p = run_cli(suite_command(write_suite(workspace, suite_doc(), "ok.json"), tmp_path / "o", str(tmp_path / "nope")),
                check_rc=2)
    assert "hierslam_run not found" in p.stderr and "Traceback" not in p.stderr


def test_threads_split_the_cores():
    assert split_threads(2, None, 16) == 8
    assert split_threads(3, None, 16) == 5
    assert split_threads(2, 1, 2) == 1
    with pytest.raises(Exception, match="is more than the 2 cores"):
        split_threads(2, 2, 2)


def test_compare_prints_signed_differences(workspace, hierslam_run, tmp_path):
    base = dict(semantic=["none"], datasets=[{"kind": "replica", "data_root": "data", "sequences": ["room0"]}])
    a = write_suite(workspace, suite_doc(configs={"gn": "tiny.json"}, **base), "a.json")
    b = write_suite(workspace, suite_doc(configs={"adam": {"file": "tiny.json", "set": {
        "tracking": {"optimizer": "adam", "iterations": 3}}}}, **base), "b.json")
    run_cli(suite_command(a, tmp_path / "a", hierslam_run), check_rc=0)
    run_cli(suite_command(b, tmp_path / "b", hierslam_run), check_rc=0)
    p = run_cli([sys.executable, "-m", "hierslam_suite", "compare", str(tmp_path / "a"), str(tmp_path / "b")], check_rc=0)
    assert "config: A gn, B adam" in p.stdout
    assert "matched on dataset, sequence: 1 runs done in both" in p.stdout

    def metric(folder, key):
        with open(folder / "results.csv") as f:
            return float(next(csv.DictReader(f))[key])

    diff = metric(tmp_path / "b", "psnr_db") - metric(tmp_path / "a", "psnr_db")
    row = [ln for ln in p.stdout.splitlines() if ln.strip().startswith("room0")][0].split()
    assert row[3] == f"{diff:+.2f}"  # ATE RMSE, ATE mean, PSNR
    p = run_cli([sys.executable, "-m", "hierslam_suite", "compare", str(tmp_path / "a"), str(tmp_path / "zz")], check_rc=2)
    assert f"{tmp_path / 'zz'}: cannot read" in p.stderr and "Traceback" not in p.stderr


def test_ray_engine_without_ray_says_how_to_install(workspace, tmp_path):
    try:
        import ray  # noqa: F401
        pytest.skip("Ray is installed here")
    except ImportError:
        pass
    path = write_suite(workspace, suite_doc(), "ok.json")
    p = run_cli([*suite_command(path, tmp_path / "o", "/bin/true"), "--engine", "ray"], check_rc=2)
    assert 'needs Ray: pip install "./python[ray]"' in p.stderr and "Traceback" not in p.stderr


def test_changed_run_is_not_mixed_in(workspace, hierslam_run, tmp_path):
    """The same run name made with other settings (the suite's "set" edited) is reported, not
    counted as done and not overwritten."""
    base = dict(semantic=["none"], datasets=[{"kind": "replica", "data_root": "data", "sequences": ["room0"]}])
    path = write_suite(workspace, suite_doc(configs={"gn": "tiny.json"}, **base), "changed.json")
    out = tmp_path / "changed"
    run_cli(suite_command(path, out, hierslam_run), check_rc=0)
    path = write_suite(workspace, suite_doc(configs={"gn": {"file": "tiny.json", "set": {"mapping": {"iterations": 5}}}},
                                            **base), "changed.json")
    p = run_cli(suite_command(path, out, hierslam_run, "--retry-failed", "--resume"), check_rc=1)
    assert "1 changed (skipped)" in p.stdout and "made with other settings" in p.stdout
    assert len(read_status(out, "replica-room0.gn.none.cpu")["attempts"]) == 1


def test_results_and_dry_run(local_suite, workspace, hierslam_run, tmp_path):
    out, _ = local_suite
    before = open(out / "results.md").read()
    os.unlink(out / "results.md")
    p = run_cli([sys.executable, "-m", "hierslam_suite", "results", str(out)], check_rc=0)
    assert open(out / "results.md").read() == before
    p = run_cli(suite_command(str(workspace / "base.json"), tmp_path / "dry", hierslam_run, "--dry-run"), check_rc=1)
    assert p.stdout.count("new         start") == 8
    assert not os.listdir(tmp_path / "dry" / "runs")
    p = run_cli([sys.executable, "-m", "hierslam_suite", "results", str(tmp_path / "nowhere")], check_rc=2)
    assert "runs.json: cannot read" in p.stderr


def test_one_suite_process_per_folder(workspace, tmp_path):
    import fcntl

    out = tmp_path / "locked"
    (out / "runs").mkdir(parents=True)
    with open(out / ".lock", "w") as lock:
        lock.write("pid 1 on elsewhere\n")
        lock.flush()
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        p = run_cli(suite_command(write_suite(workspace, suite_doc(), "ok.json"), out, "/bin/true"), check_rc=2)
    assert f"{out}: in use by pid 1 on elsewhere" in p.stderr


def test_explicit_run_list(workspace, binaries):
    doc = suite_doc(seeds=[0, 1], runs=[
        {"sequence": "room1", "config": "adam", "semantic": "hier", "seed": 1},
        {"sequence": "room0", "config": "gn", "seed": 0},
    ])
    runs = expand_runs(load_suite(write_suite(workspace, doc, "explicit.json")))
    assert [r.name for r in runs] == ["replica-room1.adam.hier-replica.cpu.seed1", "replica-room0.gn.none.cpu.seed0"]
    doc["runs"].append({"sequence": "room0", "config": "gn", "seed": 0})
    with pytest.raises(Exception, match=r"runs\[2\]: the same run as runs\[1\]"):
        expand_runs(load_suite(write_suite(workspace, doc, "explicit.json")))
