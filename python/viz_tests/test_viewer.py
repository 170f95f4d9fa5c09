"""hierslam.viz: a tiny run logged live and a run folder turned into a recording, read back
with Rerun's API; the web viewer in headless Chromium."""
import json
import os
import shutil
import subprocess
import sys
import time
import urllib.request

import numpy as np
import pytest

pytest.importorskip("rerun", reason="the Rerun SDK is not installed (pip install \"./python[viewer]\")")
hierslam = pytest.importorskip("hierslam")
if not hasattr(hierslam, "render"):  # pragma: no cover
    pytest.skip("not the compiled hierslam package (PYTHONPATH=<build>/python)", allow_module_level=True)
from hierslam import viz
from hierslam.viz import cli
from hierslam.viz import entities as E
from hierslam.viz.recording import free_port

from conftest import FRAMES, TREE
from headless_chromium import distinct_colours, find_chromium, screenshot_when_drawn
from recording_reader import Recording

LEVELS = hierslam.Tree.load(TREE).num_levels


def frame_records(run_dir):
    with open(os.path.join(run_dir, "frames.jsonl")) as f:
        return [json.loads(line) for line in f]


def per_frame_entities():
    """What every frame logs, live and from a run folder."""
    return [E.CAMERA, E.PATH_ESTIMATE, E.GAUSSIANS, E.KEYFRAMES, E.SECONDS_PER_FRAME]


def test_analytics_are_off():
    import rerun_bindings
    assert rerun_bindings.analytics_allowed() is False


def test_live_run_logs_every_frame(live_run):
    out, rrd, metrics = live_run
    rec = Recording(rrd)
    for entity in per_frame_entities() + [E.INPUT_COLOR, E.INPUT_DEPTH, E.RENDER_COLOR, E.RENDER_DEPTH, E.LABELS,
                                          E.PREDICTION]:
        assert rec.frames_of(entity) == set(range(FRAMES)), entity
    for level in range(LEVELS):
        assert rec.frames_of(E.LEVEL.format(level)) == set(range(FRAMES))
    # Frame 0 is not tracked: the tracking figures start at frame 1.
    assert rec.frames_of(E.TRACKING_LOSS) == set(range(1, FRAMES))
    assert rec.frames_of(E.TRACKING_ITERATIONS) == set(range(1, FRAMES))
    # The map after each mapping step, as the run's frames.jsonl says they happened.
    mapped = {r["frame"] for r in frame_records(out) if r["mapped"]}
    assert mapped and rec.frames_of(E.MAP) == mapped
    for level in range(LEVELS):
        assert rec.frames_of(E.MAP_LEVEL.format(level)) == mapped
    assert "/" + E.PATH_GROUND_TRUTH in rec.static
    # The last map logged is the run's final map (no mapping after it), every Gaussian of it.
    final = rec.values(E.MAP, "Points3D:positions")[-1]
    assert len(final) == metrics["num_gaussians"]
    # The camera follows the estimate: the last transform is the last line of traj_est.txt.
    c2w = hierslam.read_tum_trajectory(os.path.join(out, "traj_est.txt"))[-1].camera_to_world
    assert np.allclose(rec.values(E.CAMERA, "Transform3D:translation")[-1], c2w[:3, 3], atol=1e-5)


def test_map_points_within_budget(live_run):
    out, _, metrics = live_run
    n = int(metrics["num_gaussians"])
    budget = n // 3
    rrd = os.path.join(os.path.dirname(out), "budget.rrd")
    logger = viz.Logger.open("save:" + rrd, point_budget=budget)
    viz.log_run_folder(out, logger, say=lambda m: None)
    logger.rec.flush()
    logger.rec.disconnect()
    rec = Recording(rrd)
    for entity in [E.MAP] + [E.MAP_LEVEL.format(level) for level in range(LEVELS)]:
        sizes = [len(p) for p in rec.values(entity, "Points3D:positions")]
        assert sizes == [budget], (entity, sizes)
    radii = rec.values(E.MAP, "Points3D:radii")[-1]
    assert 0 < min(radii) and max(radii) < 1.0  # the Gaussians' radii, metres


def test_subsample_is_deterministic_and_bounded():
    from hierslam.viz.map_points import subsample_indices
    a, b = subsample_indices(1000, 300), subsample_indices(1000, 300)
    assert len(a) == 300 and np.array_equal(a, b) and len(np.unique(a)) == 300
    assert np.array_equal(subsample_indices(10, 300), np.arange(10))
    with pytest.raises(ValueError):
        subsample_indices(10, 0)


def test_semantic_annotations_name_the_tree(live_run):
    _, rrd, _ = live_run
    rec = Recording(rrd)
    tree = hierslam.Tree.load(TREE)
    for entity, expected in ((E.LEVELS, tree.nodes), (E.MAP_LEVELS, tree.nodes), (E.CLASSES, tree.classes)):
        ((context,),) = rec.values(entity, "AnnotationContext:context")  # one row, one context
        named = {c["class_id"]: c["class_description"]["info"]["label"] for c in context}
        assert named == {n.id: n.name for n in expected}, entity
    # The decoded levels are node ids of the tree, each of its own level.
    level_of = {n.id: n.level for n in tree.nodes}
    for level in range(LEVELS):
        ids = np.array(rec.values(E.MAP_LEVEL.format(level), "Points3D:class_ids")[-1])
        assert ids.size and all(level_of[int(i)] == level for i in np.unique(ids))


def view_folder(run_dir, rrd, *extra):
    return cli.main([run_dir, "--save", rrd, *extra])


def test_view_folder_gives_the_same_entities(live_run, tmp_path):
    out, live_rrd, _ = live_run
    rrd = str(tmp_path / "folder.rrd")
    assert view_folder(out, rrd) == 0
    live, folder = Recording(live_rrd), Recording(rrd)
    # Everything the live run logged, plus what only the finished run has (metrics.json).
    assert live.entities <= folder.entities, live.entities - folder.entities
    assert folder.entities - live.entities == {"/" + E.METRICS}
    for entity in per_frame_entities():
        assert folder.frames_of(entity) == set(range(FRAMES)), entity
    # The panels are logged at the evaluated frames (renders/frame%06d.png).
    evaluated = {int(n[5:11]) for n in os.listdir(os.path.join(out, "renders")) if n.endswith("_semantic_ids.png")}
    assert evaluated and folder.frames_of(E.PREDICTION) == evaluated
    assert folder.frames_of(E.RENDER_COLOR) == evaluated
    assert folder.frames_of(E.MAP) == {FRAMES - 1}


def test_view_folder_missing_and_bad_files(live_run, tmp_path, capsys):
    out, _, _ = live_run
    partial = str(tmp_path / "partial")
    shutil.copytree(out, partial)
    os.remove(os.path.join(partial, "map.ply"))
    assert view_folder(partial, str(tmp_path / "a.rrd")) == 0
    assert "map.ply is missing" in capsys.readouterr().err
    assert "/" + E.MAP not in Recording(str(tmp_path / "a.rrd")).entities

    with open(os.path.join(partial, "frames.jsonl"), "a") as f:
        f.write("{not json\n")
    assert view_folder(partial, str(tmp_path / "b.rrd")) == 2
    err = capsys.readouterr().err
    assert "frames.jsonl, line 7" in err and "not a JSON object" in err

    os.remove(os.path.join(partial, "frames.jsonl"))
    with open(os.path.join(partial, "camera.json"), "w") as f:
        f.write('{"fx": 1}')
    assert view_folder(partial, str(tmp_path / "c.rrd")) == 2
    assert "camera.json: expected numbers" in capsys.readouterr().err

    empty = tmp_path / "empty"
    empty.mkdir()
    assert view_folder(str(empty), str(tmp_path / "d.rrd")) == 2
    assert "neither frames.jsonl nor traj_est.txt" in capsys.readouterr().err
    assert view_folder(str(tmp_path / "nowhere"), str(tmp_path / "e.rrd")) == 2
    assert "no such folder" in capsys.readouterr().err


def test_streaming_api_with_a_logger(sequence, tmp_path):
    ds = hierslam.open_dataset("replica", *sequence, downscale=0.5, max_frames=3)
    config = hierslam.load_config({"tracking": {"iterations": 5}, "mapping": {"iterations": 5, "map_every": 2}})
    slam = hierslam.Slam(config, ds.intrinsics, len(ds))
    rrd = str(tmp_path / "stream.rrd")
    logger = viz.Logger.open("save:" + rrd, point_budget=1000)
    logger.log_setup(ds.intrinsics)
    for frame in ds:
        logger.log_step(slam, frame, slam.step(frame))
    logger.rec.flush()
    logger.rec.disconnect()
    rec = Recording(rrd)
    assert rec.frames_of(E.CAMERA) == {0, 1, 2}
    assert rec.frames_of(E.MAP) == {r.index for r in slam.reports if r.mapped}
    assert rec.values(E.KEYFRAMES, "Scalars:scalars")[-1] == [slam.keyframe_count]
    assert all(len(p) <= 1000 for p in rec.values(E.MAP, "Points3D:positions"))


def test_bad_viewer_arguments(sequence, tmp_path):
    ds = hierslam.open_dataset("replica", *sequence, max_frames=1)
    with pytest.raises(ValueError, match="viewer 'nowhere'"):
        hierslam.run_slam(ds, hierslam.load_config({}), str(tmp_path / "x"), viewer="nowhere")
    with pytest.raises(ValueError, match="point_budget"):
        viz.Logger.open("save:" + str(tmp_path / "y.rrd"), point_budget=0)
    with pytest.raises(SystemExit):
        cli.main(["--live", str(tmp_path)])
    with pytest.raises(SystemExit):  # --live cannot follow a run whose folder it does not know
        cli.main(["--live", "--", "hierslam_run", "--dataset", "replica"])
    assert cli.main(["--live", "--save", str(tmp_path / "z.rrd"), "--", str(tmp_path / "no-such-command"),
                     "--out", str(tmp_path / "out")]) == 2


def test_live_command_line(sequence, tmp_path, monkeypatch):
    """hierslam-view --live -- hierslam_run ...: the frames and the map snapshots while it runs,
    then the final map."""
    run = os.environ.get("HIERSLAM_RUN") or shutil.which("hierslam_run")
    if not run:
        pytest.skip("hierslam_run not found (ctest sets HIERSLAM_RUN)")
    # Polled often, so that frame 0's snapshot is seen before frame 5's mapping step replaces it
    # (tracking four frames and 36 mapping iterations take far longer than this).
    monkeypatch.setattr(cli, "POLL_SECONDS", 0.01)
    out, rrd = str(tmp_path / "run"), str(tmp_path / "live_cli.rrd")
    root, seq = sequence
    rc = cli.main(["--live", "--save", rrd, "--", run, "--dataset", "replica", "--data-root", root, "--seq", seq,
                   "--config", os.path.join(os.path.dirname(TREE), "..", "..", "configs", "replica_fast.json"),
                   "--out", out, "--quiet"])
    assert rc == 0
    rec = Recording(rrd)
    for entity in per_frame_entities():
        assert rec.frames_of(entity) == set(range(FRAMES)), entity
    records = frame_records(out)
    mapped = {r["frame"] for r in records if r["mapped"]}
    # The map after frame 0's mapping step (--live-map, added by --live) before the run ended,
    # every Gaussian of it; then the final map at the last frame.
    assert 0 in rec.frames_of(E.MAP) and rec.frames_of(E.MAP) <= mapped | {FRAMES - 1}
    first = [v for f, v in rec.rows[("/" + E.MAP, "Points3D:positions")] if f == 0][0]
    assert len(first) == records[0]["gaussians"]
    assert not os.path.exists(os.path.join(out, "map_live.ply")), "removed by the finished run"


def snapshot_bytes(gaussian_map, frame, tmp_path):
    """A map as map_live.ply's bytes: save_map_ply's, with the header's "comment frame N"."""
    path = str(tmp_path / "snapshot.ply")
    hierslam.save_map_ply(path, gaussian_map)
    with open(path, "rb") as f:
        data = f.read()
    return data.replace(b"comment hierslam map\n", b"comment hierslam map\ncomment frame %d\n" % frame, 1)


def test_live_map_snapshots_and_bad_ones(live_run, tmp_path):
    """LiveMap.poll: a new snapshot is logged at the frame it names, an unchanged one not again;
    a missing one is nothing yet; a cut-short or corrupt one is said, naming the file, and skipped."""
    out, _, metrics = live_run
    run_dir = tmp_path / "running"
    run_dir.mkdir()
    final = hierslam.load_map_ply(os.path.join(out, "map.ply"))
    rrd = str(tmp_path / "snap.rrd")
    logger = viz.Logger.open("save:" + rrd)
    said = []
    live = viz.LiveMap(str(run_dir), say=said.append)
    assert live.poll(logger) is False and not said  # no snapshot yet
    path = run_dir / "map_live.ply"
    good = snapshot_bytes(final, 3, tmp_path)
    path.write_bytes(good)
    assert live.poll(logger) is True
    assert live.poll(logger) is False  # unchanged
    path.write_bytes(good[:len(good) // 2])  # what a reader of a non-atomic write could see
    assert live.poll(logger) is False
    path.write_bytes(b"ply\nnot a header\n")
    assert live.poll(logger) is False
    assert len(said) == 2 and all(str(path) in m and "map snapshot skipped" in m for m in said), said
    assert "truncated" in said[0] or "data" in said[0], said[0]
    path.write_bytes(snapshot_bytes(final, 4, tmp_path))
    assert live.poll(logger, fallback_frame=9) is True
    os.remove(path)
    assert live.poll(logger) is False and len(said) == 2  # removed (the run finished): nothing to say
    # A snapshot older than the followed run (an earlier run's) is left out.
    path.write_bytes(good)
    os.utime(path, (1, 1))
    assert viz.LiveMap(str(run_dir), since=time.time() - 1, say=said.append).poll(logger) is False
    logger.rec.flush()
    logger.rec.disconnect()
    rec = Recording(rrd)
    assert rec.frames_of(E.MAP) == {3, 4}
    assert [len(p) for p in rec.values(E.MAP, "Points3D:positions")] == [metrics["num_gaussians"]] * 2


def test_view_folder_of_a_stopped_live_map_run(live_run, tmp_path, capsys):
    """A stopped --live-map run has no map.ply but its last map_live.ply: that map, at its frame."""
    out, _, metrics = live_run
    stopped = str(tmp_path / "stopped")
    shutil.copytree(out, stopped)
    final = hierslam.load_map_ply(os.path.join(stopped, "map.ply"))
    os.remove(os.path.join(stopped, "map.ply"))
    with open(os.path.join(stopped, "map_live.ply"), "wb") as f:
        f.write(snapshot_bytes(final, 2, tmp_path))
    rrd = str(tmp_path / "stopped.rrd")
    assert view_folder(stopped, rrd) == 0
    assert "map.ply is missing" in capsys.readouterr().err
    rec = Recording(rrd)
    assert rec.frames_of(E.MAP) == {2}
    assert len(rec.values(E.MAP, "Points3D:positions")[-1]) == metrics["num_gaussians"]


def test_live_command_gets_the_live_map_flag():
    assert cli.with_live_map(["hierslam_run", "--out", "x"]) == ["hierslam_run", "--out", "x", "--live-map"]
    assert cli.with_live_map(["hierslam_run", "--live-map", "--out", "x"]) == ["hierslam_run", "--live-map", "--out", "x"]


def wait_for_http(url, timeout=60):
    deadline = time.time() + timeout
    while time.time() < deadline:
        try:
            with urllib.request.urlopen(url, timeout=5) as r:
                if r.status == 200:
                    return
        except OSError:
            time.sleep(0.5)
    raise TimeoutError(f"{url} did not answer in {timeout} s")


def test_web_viewer_in_headless_chromium(live_run, tmp_path):
    chromium = find_chromium()
    if not chromium:
        pytest.skip("Chromium not installed (apt-get install chromium)")
    out, _, _ = live_run
    port = free_port()
    proc = subprocess.Popen([sys.executable, "-m", "hierslam.viz.cli", out, "--serve", "--web-port", str(port)],
                            stderr=subprocess.PIPE, text=True)
    try:
        line = ""
        while "web viewer on" not in line:
            line = proc.stderr.readline()
            assert line, "hierslam-view --serve exited before serving"
        url = line.split("web viewer on ", 1)[1].strip()
        assert url.startswith(f"http://127.0.0.1:{port}/")
        wait_for_http(url)
        png = screenshot_when_drawn(url, chromium, timeout=120)
        (tmp_path / "viewer.png").write_bytes(png)
        # A blank page has a handful of colours; the viewer with a map, images and plots thousands.
        assert distinct_colours(png) >= 500
    finally:
        proc.terminate()
        proc.wait(timeout=30)


def segmentation_at(rec, entity, frame):
    """The SegmentationImage of `entity` logged at `frame`, as an (H, W) array."""
    (fmt,) = [v for f, v in rec.rows[("/" + entity, "SegmentationImage:format")] if f == frame]
    (buf,) = [v for f, v in rec.rows[("/" + entity, "SegmentationImage:buffer")] if f == frame]
    (fmt,), (buf,) = fmt, buf  # one image per row: its format, its bytes (as a list of ints)
    assert fmt["channel_datatype"] == 8  # U16 (Rerun's ChannelDatatype)
    return np.frombuffer(bytes(buf), np.uint16).reshape(fmt["height"], fmt["width"])


def test_live_prediction_is_the_runs_with_class_annotations(live_run):
    """The live prediction (argmax of F over the rendered embedding) and levels (the run's
    path_head decoder, with F) at the last mapped frame, whose map and F are the final ones, are
    the run's own evaluation panel there; the prediction's ids are annotated with class names."""
    from hierslam.viz.run_folder import read_png, split_tiles
    out, rrd, _ = live_run
    rec = Recording(rrd)
    tree = hierslam.Tree.load(TREE)
    ((context,),) = rec.values(E.CLASSES, "AnnotationContext:context")
    named = {c["class_id"]: c["class_description"]["info"]["label"] for c in context}
    # The last mapping step's frame: from there on the map and F are the final ones.
    last = max(r["frame"] for r in frame_records(out) if r["mapped"])
    panel_path = os.path.join(out, "renders", f"frame{last:06d}_semantic_ids.png")
    assert os.path.isfile(panel_path), "replica_fast evaluates the frames it maps on (every 5th)"
    _, prediction, *levels = split_tiles(read_png(panel_path), 2 + LEVELS, panel_path)
    live = segmentation_at(rec, E.PREDICTION, last)
    assert live.shape == prediction.shape
    assert set(np.unique(live)) <= set(named) == {c.id for c in tree.classes}
    assert len(np.unique(live)) > 1
    # Exactly: the same map, pose, rasterizer and F (decoder="path" differs on a few pixels).
    assert np.array_equal(live, prediction), np.mean(live == prediction)
    for level, tile in enumerate(levels):
        ids = segmentation_at(rec, E.LEVEL.format(level), last)
        assert np.array_equal(ids, tile), (level, np.mean(ids == tile))


def test_semantic_id_panels_hold_class_and_node_ids(live_run, sequence):
    """renders/frame%06d_semantic_ids.png: labels | prediction (class ids) | each level's node ids."""
    from hierslam.viz.run_folder import read_png, split_tiles
    out, _, _ = live_run
    tree = hierslam.Tree.load(TREE)
    level_of = {n.id: n.level for n in tree.nodes}
    classes = {c.id for c in tree.classes}
    path = os.path.join(out, "renders", "frame000000_semantic_ids.png")
    panel = read_png(path)
    assert panel.dtype == np.uint16 and panel.shape == (45, 80 * (2 + LEVELS))
    labels, prediction, *levels = split_tiles(panel, 2 + LEVELS, path)
    ds = hierslam.open_dataset("replica", *sequence, downscale=0.5)
    assert np.array_equal(labels, ds[0].labels)
    assert set(np.unique(prediction)) <= classes
    for level, tile in enumerate(levels):
        assert all(level_of[int(i)] == level for i in np.unique(tile)), level



def test_flat_semantics_live_and_from_the_folder(sequence, tmp_path):
    """Flat mode: the map's channels are the classes, not the tree's levels, so the levels come
    only from the run's own id panels (no per-level map)."""
    ds = hierslam.open_dataset("replica", *sequence, downscale=0.5, max_frames=3)
    config = hierslam.load_config(os.path.join(os.path.dirname(TREE), "..", "..", "configs", "replica_fast.json"))
    config.downscale = 1.0
    out, live_rrd, folder_rrd = str(tmp_path / "run"), str(tmp_path / "live.rrd"), str(tmp_path / "folder.rrd")
    hierslam.run_slam(ds, config, out, viewer="save:" + live_rrd, semantic_mode="flat", tree=TREE, progress=False)
    live = Recording(live_rrd)
    assert live.frames_of(E.LABELS) == {0, 1, 2}
    assert not any(e.startswith("/" + E.MAP_LEVELS + "/") for e in live.entities)
    # F's prediction and the levels of the predicted classes, as the run's evaluation has them.
    assert live.frames_of(E.PREDICTION) == {0, 1, 2}
    tree = hierslam.Tree.load(TREE)
    prediction = segmentation_at(live, E.PREDICTION, 2)
    assert set(np.unique(prediction)) <= {c.id for c in tree.classes}
    for level in range(LEVELS):
        ids = segmentation_at(live, E.LEVEL.format(level), 2)
        assert all(ids[prediction == c][0] == tree.class_path(int(c))[level] for c in np.unique(prediction))
    assert view_folder(out, folder_rrd) == 0
    folder = Recording(folder_rrd)
    assert folder.frames_of(E.LEVEL.format(LEVELS - 1)) == {0}
    assert folder.frames_of(E.MAP) == {2}


def test_tracking_failures_are_events(live_run, tmp_path):
    """A frame whose record says tracking failed is a warning in `events` at that frame."""
    out, _, _ = live_run
    folder = str(tmp_path / "failed")
    shutil.copytree(out, folder)
    records = frame_records(folder)
    records[3].update(tracking_failed=True, tracking_failure="too few pixels in view")
    with open(os.path.join(folder, "frames.jsonl"), "w") as f:
        f.writelines(json.dumps(r) + "\n" for r in records)
    rrd = str(tmp_path / "failed.rrd")
    assert view_folder(folder, rrd) == 0
    rows = Recording(rrd).rows[("/" + E.EVENTS, "TextLog:text")]
    failures = [(frame, text) for frame, text in rows if "tracking failed" in str(text)]
    assert failures == [(3, ["frame 3: tracking failed: too few pixels in view"])], failures
    levels = dict(Recording(rrd).rows[("/" + E.EVENTS, "TextLog:level")])
    assert levels[3] == ["WARN"]
