"""scripts/get_dataset.sh on small archives made here, fed through --archive and
HIERSLAM_DATA_MIRROR (a folder, or a file:// URL for the download path): unpacking, the layout
checks, the ICL conversion, idempotence and the errors. Where HIERSLAM_BIN_DIR holds
hierslam_render, the unpacked sequences are also opened with the real readers.

The images are PNGs written with zlib (OpenCV tells the format from the bytes, so a PNG named
frame000000.jpg reads as Replica's colour image does)."""
import io
import json
import os
import shutil
import struct
import subprocess
import tarfile
import zipfile
import zlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "get_dataset.sh"
BIN_DIR = Path(os.environ.get("HIERSLAM_BIN_DIR", ROOT / "build" / "bin"))


def png(width, height, bit_depth, channels, row_pixel):
    """A PNG whose row y is row_pixel(y) (a tuple of `channels` 8- or 16-bit ints) throughout."""
    color_type = {1: 0, 3: 2}[channels]
    fmt = ">" + ("B" if bit_depth == 8 else "H") * channels
    rows = b"".join(b"\0" + struct.pack(fmt, *row_pixel(y)) * width for y in range(height))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", width, height, bit_depth, color_type, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b"")


# Replica's archive carries its cam_params.json, so its frames can be tiny; TUM's and ICL's
# readers take the 640x480 calibrations, so theirs have the real size.
SMALL = (8, 6)
FULL = (640, 480)


def color_png(i, size=FULL):
    return png(size[0], size[1], 8, 3, lambda y: (40 + 10 * i, 100, y % 256))


def depth_png(value, size=FULL):
    return png(size[0], size[1], 16, 1, lambda y: (value,))


def pose_rows(i):
    """A camera-to-world pose: identity rotation, moving along x."""
    return [[1, 0, 0, 0.01 * i], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]


def cam_params(scale):
    w, h = SMALL
    return json.dumps({"camera": {"w": w, "h": h, "fx": 10, "fy": 10, "cx": 3.5, "cy": 2.5, "scale": scale}})


# ---- Archives in the public layouts -----------------------------------------------------------

def replica_zip(path, scenes=("office0", "room0"), frames=3, skip=None):
    """Replica.zip as NICE-SLAM's: Replica/<seq>/results/frame%06d.jpg, depth%06d.png,
    Replica/<seq>/traj.txt, Replica/cam_params.json. `skip` leaves that member out."""
    members = {"Replica/cam_params.json": cam_params(6553.5).encode()}
    for seq in scenes:
        traj = ""
        for i in range(frames):
            members["Replica/%s/results/frame%06d.jpg" % (seq, i)] = color_png(i, SMALL)
            members["Replica/%s/results/depth%06d.png" % (seq, i)] = depth_png(6553 * 2, SMALL)
            traj += " ".join(str(v) for row in pose_rows(i) for v in row) + "\n"
        members["Replica/%s/traj.txt" % seq] = traj.encode()
        members["Replica/%s_mesh.ply" % seq] = b"ply\n"
    with zipfile.ZipFile(path, "w") as z:
        for name, data in members.items():
            if name != skip:
                z.writestr(name, data)
    return path


def add_bytes(tar, name, data):
    info = tarfile.TarInfo(name)
    info.size = len(data)
    tar.addfile(info, io.BytesIO(data))


def tum_tgz(path, name="rgbd_dataset_freiburg1_desk", frames=3, list_missing=False):
    """A TUM sequence: <name>/rgb.txt, depth.txt, groundtruth.txt, rgb/, depth/."""
    with tarfile.open(path, "w:gz") as tar:
        rgb, depth, gt = "# color images\n", "# depth maps\n", "# timestamp tx ty tz qx qy qz qw\n"
        for i in range(frames):
            t = 1305031102.0 + 0.1 * i
            rgb += "%.6f rgb/%.6f.png\n" % (t, t)
            depth += "%.6f depth/%.6f.png\n" % (t + 0.005, t + 0.005)
            gt += "%.4f %.4f 0 0 0 0 0 1\n" % (t, 0.01 * i)
            add_bytes(tar, "%s/rgb/%.6f.png" % (name, t), color_png(i))
            add_bytes(tar, "%s/depth/%.6f.png" % (name, t + 0.005), depth_png(10000))
        if list_missing:
            rgb += "1305031199.000000 rgb/1305031199.000000.png\n"
        add_bytes(tar, name + "/rgb.txt", rgb.encode())
        add_bytes(tar, name + "/depth.txt", depth.encode())
        add_bytes(tar, name + "/groundtruth.txt", gt.encode())
    return path


def icl_tgz(path, frames=4):
    """An ICL-NUIM TUM-format archive, flat: rgb/N.png, depth/N.png, associations.txt."""
    with tarfile.open(path, "w:gz") as tar:
        assoc = ""
        for i in range(frames):
            add_bytes(tar, "rgb/%d.png" % i, color_png(i))
            add_bytes(tar, "depth/%d.png" % i, depth_png(5000 + 100 * i))
            assoc += "%d depth/%d.png %d rgb/%d.png\n" % (i, i, i, i)
        add_bytes(tar, "associations.txt", assoc.encode())
    return path


def icl_gt(path, frames=4, first=1):
    """livingRoomN.gt.freiburg: "N tx ty tz qx qy qz qw"; frames before `first` have none."""
    lines = ["%d %.3f 0 -2.25 0 0 0.0998334 0.9950042" % (i, 0.01 * i) for i in range(first, frames)]
    path.write_text("\n".join(lines) + "\n")
    return path


# ---- Running the script -----------------------------------------------------------------------

def run(args, env_extra=None, ok=True):
    env = dict(os.environ)
    env.pop("HIERSLAM_DATA_MIRROR", None)
    env.pop("HIERSLAM_DATA_DIR", None)
    env.update(env_extra or {})
    p = subprocess.run(["bash", str(SCRIPT)] + [str(a) for a in args], env=env,
                       capture_output=True, text=True, timeout=120)
    if ok:
        assert p.returncode == 0, p.stdout + p.stderr
    else:
        assert p.returncode != 0, p.stdout + p.stderr
    return p


def tree_state(folder):
    """{relative path: (size, mtime_ns)} of every file under folder."""
    return {str(f.relative_to(folder)): (f.stat().st_size, f.stat().st_mtime_ns)
            for f in Path(folder).rglob("*") if f.is_file()}


def no_leftovers(dataset_dir):
    return [p.name for p in Path(dataset_dir).iterdir() if p.name.startswith(".unpack")] if Path(dataset_dir).exists() else []


def opens_with_reader(tmp_path, kind, data_root, seq, frames, downscale):
    """hierslam_render opens the sequence with the real reader and renders every frame; returns
    its report line ("<kind> <path>, N frames, WxH, fx ...")."""
    render = BIN_DIR / "hierslam_render"
    if not render.exists():
        pytest.skip("no %s (set HIERSLAM_BIN_DIR)" % render)
    out = tmp_path / ("render-" + kind)
    p = subprocess.run([str(render), "--dataset", kind, "--data-root", str(data_root), "--seq", seq,
                        "--out", str(out), "--threads", "1", "--downscale", str(downscale)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    report = p.stdout + p.stderr
    assert ", %d frames," % frames in report, report
    return report


# ---- Replica ----------------------------------------------------------------------------------

def test_replica_from_mirror_folder_then_noop(tmp_path):
    mirror = tmp_path / "mirror"
    mirror.mkdir()
    replica_zip(mirror / "Replica.zip")
    data = tmp_path / "data"
    run(["--data-dir", data, "replica", "office0"], {"HIERSLAM_DATA_MIRROR": str(mirror)})
    seq = data / "replica" / "office0"
    assert sorted(p.name for p in (seq / "results").iterdir()) == [
        "depth000000.png", "depth000001.png", "depth000002.png",
        "frame000000.jpg", "frame000001.jpg", "frame000002.jpg"]
    assert (seq / "traj.txt").is_file()
    assert (data / "replica" / "cam_params.json").is_file()
    assert not (data / "replica" / "room0").exists(), "only the scene asked for"
    assert (mirror / "Replica.zip").exists(), "a mirror's archive is never deleted"
    assert no_leftovers(data / "replica") == []

    # A second run finds it complete: no fetch (the mirror is gone), nothing rewritten.
    before = tree_state(data)
    shutil.rmtree(mirror)
    p = run(["--data-dir", data, "replica", "office0"], {"HIERSLAM_DATA_MIRROR": str(mirror)})
    assert "already complete" in p.stdout
    assert tree_state(data) == before

    assert "8x6, fx 10.0 fy 10.0" in opens_with_reader(tmp_path, "replica", data / "replica", "office0", 3, 1)


def test_replica_missing_member_keeps_nothing(tmp_path):
    archive = replica_zip(tmp_path / "Replica.zip", skip="Replica/office0/results/depth000001.png")
    data = tmp_path / "data"
    p = run(["--data-dir", data, "--archive", archive, "replica", "office0"], ok=False)
    assert "depth000001.png" in p.stderr, p.stderr
    assert "nothing of it was moved" in p.stderr
    assert not (data / "replica" / "office0").exists()
    assert no_leftovers(data / "replica") == []
    assert archive.exists(), "an --archive file is never deleted"


def test_replica_corrupt_zip(tmp_path):
    good = replica_zip(tmp_path / "good.zip").read_bytes()
    archive = tmp_path / "Replica.zip"
    archive.write_bytes(good[: len(good) // 2])
    data = tmp_path / "data"
    p = run(["--data-dir", data, "--archive", archive, "replica", "office0"], ok=False)
    assert "corrupt or truncated" in p.stderr, p.stderr
    assert not (data / "replica" / "office0").exists()
    assert no_leftovers(data / "replica") == []


def test_unknown_sequences_and_dataset_list_the_known_ones(tmp_path):
    data = ["--data-dir", tmp_path / "data"]
    p = run(data + ["replica", "office9"], ok=False)
    assert 'unknown replica sequence "office9"' in p.stderr and "office0" in p.stderr and "room2" in p.stderr
    p = run(data + ["tum", "desk"], ok=False)
    assert 'unknown tum sequence "desk"' in p.stderr and "freiburg1_desk" in p.stderr
    p = run(data + ["icl", "kitchen_traj0"], ok=False)
    assert 'unknown icl sequence "kitchen_traj0"' in p.stderr and "living_room_traj0" in p.stderr
    p = run(data + ["kitti", "00"], ok=False)
    assert 'unknown dataset "kitti"' in p.stderr and "replica, tum, icl" in p.stderr


# ---- TUM --------------------------------------------------------------------------------------

def test_tum_from_archive_then_noop(tmp_path):
    archive = tum_tgz(tmp_path / "fr1desk.tgz")
    data = tmp_path / "data"
    run(["--data-dir", data, "--archive", archive, "tum", "freiburg1_desk"])
    seq = data / "tum" / "rgbd_dataset_freiburg1_desk"
    for name in ("rgb.txt", "depth.txt", "groundtruth.txt"):
        assert (seq / name).is_file()
    assert len(list((seq / "rgb").iterdir())) == 3 and len(list((seq / "depth").iterdir())) == 3
    assert archive.exists()
    before = tree_state(data)
    # The long name works too, and finds the sequence complete without the archive.
    p = run(["--data-dir", data, "tum", "rgbd_dataset_freiburg1_desk"],
            {"HIERSLAM_DATA_MIRROR": "file://" + str(tmp_path / "nowhere")})
    assert "already complete" in p.stdout
    assert tree_state(data) == before
    assert "320x240, fx 258." in opens_with_reader(tmp_path, "tum", data / "tum", "rgbd_dataset_freiburg1_desk", 3, 0.5)


def test_tum_download_through_file_url(tmp_path):
    """The download path (curl into .part, renamed, deleted once unpacked) on a file:// mirror."""
    mirror = tmp_path / "mirror"
    mirror.mkdir()
    tum_tgz(mirror / "rgbd_dataset_freiburg3_teddy.tgz", name="rgbd_dataset_freiburg3_teddy")
    data = tmp_path / "data"
    p = run(["--data-dir", data, "tum", "freiburg3_teddy"], {"HIERSLAM_DATA_MIRROR": "file://" + str(mirror)})
    assert "downloading file://%s/rgbd_dataset_freiburg3_teddy.tgz" % mirror in p.stdout
    assert (data / "tum" / "rgbd_dataset_freiburg3_teddy" / "rgb.txt").is_file()
    assert list((data / ".downloads").iterdir()) == [], "the download is deleted once unpacked"


def test_tum_interrupted_download_resumes(tmp_path):
    mirror = tmp_path / "mirror"
    mirror.mkdir()
    full = tum_tgz(mirror / "rgbd_dataset_freiburg1_desk.tgz").read_bytes()
    data = tmp_path / "data"
    (data / ".downloads").mkdir(parents=True)
    (data / ".downloads" / "rgbd_dataset_freiburg1_desk.tgz.part").write_bytes(full[:1000])
    p = run(["--data-dir", data, "tum", "freiburg1_desk"], {"HIERSLAM_DATA_MIRROR": "file://" + str(mirror)})
    assert "Resuming transfer from byte position 1000" in p.stderr, p.stderr
    assert (data / "tum" / "rgbd_dataset_freiburg1_desk" / "rgb.txt").is_file()


def test_tum_download_failure_names_the_url(tmp_path):
    url = "file://" + str(tmp_path / "nowhere")
    p = run(["--data-dir", tmp_path / "data", "tum", "freiburg1_xyz"], {"HIERSLAM_DATA_MIRROR": url}, ok=False)
    assert "download of %s/rgbd_dataset_freiburg1_xyz.tgz failed" % url in p.stderr, p.stderr
    assert not (tmp_path / "data" / "tum" / "rgbd_dataset_freiburg1_xyz").exists()


def test_tum_corrupt_download_is_deleted(tmp_path):
    mirror = tmp_path / "mirror"
    mirror.mkdir()
    good = tum_tgz(tmp_path / "good.tgz").read_bytes()
    (mirror / "rgbd_dataset_freiburg1_desk.tgz").write_bytes(good[: len(good) - 40])
    data = tmp_path / "data"
    p = run(["--data-dir", data, "tum", "freiburg1_desk"], {"HIERSLAM_DATA_MIRROR": "file://" + str(mirror)}, ok=False)
    assert "corrupt or truncated" in p.stderr and "it was deleted" in p.stderr, p.stderr
    assert not (data / ".downloads" / "rgbd_dataset_freiburg1_desk.tgz").exists()
    assert not (data / "tum" / "rgbd_dataset_freiburg1_desk").exists()
    assert no_leftovers(data / "tum") == []


def test_tum_listed_file_missing_from_archive(tmp_path):
    archive = tum_tgz(tmp_path / "fr1desk.tgz", list_missing=True)
    data = tmp_path / "data"
    p = run(["--data-dir", data, "--archive", archive, "tum", "freiburg1_desk"], ok=False)
    assert "rgb/1305031199.000000.png" in p.stderr and "not there" in p.stderr, p.stderr
    assert not (data / "tum" / "rgbd_dataset_freiburg1_desk").exists()
    assert no_leftovers(data / "tum") == []


def test_sha256_mismatch_and_match(tmp_path):
    archive = tum_tgz(tmp_path / "fr1desk.tgz")
    data = tmp_path / "data"
    p = run(["--data-dir", data, "--archive", archive, "--sha256", "0" * 64, "tum", "freiburg1_desk"], ok=False)
    assert "not the expected " + "0" * 64 in p.stderr, p.stderr
    assert not (data / "tum" / "rgbd_dataset_freiburg1_desk").exists()
    import hashlib
    digest = hashlib.sha256(archive.read_bytes()).hexdigest()
    run(["--data-dir", data, "--archive", archive, "--sha256", digest.upper(), "tum", "freiburg1_desk"])
    assert (data / "tum" / "rgbd_dataset_freiburg1_desk" / "rgb.txt").is_file()


# ---- ICL-NUIM ---------------------------------------------------------------------------------

def test_icl_converted_from_tum_format_then_noop(tmp_path):
    mirror = tmp_path / "mirror"
    mirror.mkdir()
    icl_tgz(mirror / "living_room_traj0_frei_png.tar.gz")
    icl_gt(mirror / "livingRoom0.gt.freiburg", first=1)
    data = tmp_path / "data"
    p = run(["--data-dir", data, "icl", "living_room_traj0"], {"HIERSLAM_DATA_MIRROR": str(mirror)})
    assert "1 without a ground-truth pose left out" in p.stdout, p.stdout
    seq = data / "icl" / "living_room_traj0"
    assert sorted(f.name for f in (seq / "image").iterdir()) == ["00001.png", "00002.png", "00003.png"]
    assert sorted(f.name for f in (seq / "depth").iterdir()) == ["00001.png", "00002.png", "00003.png"]
    assert (seq / "depth" / "00002.png").read_bytes() == depth_png(5200), "depth files moved, not re-encoded"
    cam = json.loads((seq / "cam_params.json").read_text())["camera"]
    assert cam["scale"] == 5000 and cam["fx"] == 481.2 and cam["fy"] == 480.0
    log = [line.split() for line in (seq / "trajectory.log").read_text().splitlines()]
    assert len(log) == 15
    # Frame 2's pose: t = (0.02, 0, -2.25), a rotation of 0.2 rad about z.
    rows = [[float(v) for v in line] for line in log[6:10]]
    assert rows[0][3] == pytest.approx(0.02) and rows[2][3] == pytest.approx(-2.25)
    assert rows[0][0] == pytest.approx(0.9800666, abs=1e-6) and rows[1][0] == pytest.approx(0.1986693, abs=1e-6)
    assert (seq / "groundtruth.txt").read_text() == (mirror / "livingRoom0.gt.freiburg").read_text()

    before = tree_state(data)
    shutil.rmtree(mirror)
    p = run(["--data-dir", data, "icl", "living_room_traj0_frei_png"], {"HIERSLAM_DATA_MIRROR": str(mirror)})
    assert "already complete" in p.stdout
    assert tree_state(data) == before
    # The reader takes the converted cam_params.json (481.2 x 480 at full size, here halved).
    assert "320x240, fx 240.6 fy 240.0" in opens_with_reader(tmp_path, "icl", data / "icl", "living_room_traj0", 3, 0.5)


def test_icl_office_archive_name_and_missing_frame(tmp_path):
    mirror = tmp_path / "mirror"
    mirror.mkdir()
    archive = mirror / "traj2_frei_png.tar.gz"
    with tarfile.open(archive, "w:gz") as tar:
        add_bytes(tar, "rgb/0.png", color_png(0))
        add_bytes(tar, "associations.txt", b"0 depth/0.png 0 rgb/0.png\n")
    icl_gt(mirror / "traj2.gt.freiburg", frames=1, first=0)
    data = tmp_path / "data"
    p = run(["--data-dir", data, "icl", "office_room_traj2"], {"HIERSLAM_DATA_MIRROR": str(mirror)}, ok=False)
    assert "depth/0.png" in p.stderr and "lacks" in p.stderr, p.stderr
    assert not (data / "icl" / "office_room_traj2").exists()
    assert no_leftovers(data / "icl") == []
