#!/usr/bin/env python3
"""Helpers of scripts/get_dataset.sh (Python standard library only).

  check replica SEQ_DIR ROOT_DIR   the layout src/io/replica.cpp reads
  check tum SEQ_DIR                the layout src/io/tum.cpp reads
  check icl SEQ_DIR                the layout src/io/icl.cpp reads
  find-dir TREE FILE               the one folder under TREE holding FILE (an archive's top folder)
  convert-icl SRC GT DEST          an ICL-NUIM TUM-format tree (rgb/N.png, depth/N.png,
                                   associations.txt) and its N.gt.freiburg -> the icl layout in DEST

Exit status 0 when the check or conversion succeeds; otherwise 1 with the reasons on stderr.
"""
import json
import math
import os
import re
import shutil
import sys

# ICL-NUIM's camera as its page (https://www.doc.ic.ac.uk/~ahanda/VaFRIC/iclnuim.html) lists it:
# fx = 481.20, fy = -480.00, cx = 319.50, cy = 239.50, 640x480. The readers take positive focal
# lengths, so fy = 480 is written; whether the ground truth then needs a y flip has not been
# checked on the real archives. Depth of the TUM-format archives: a value of 5000 is 1 m.
ICL_CAMERA = {"w": 640, "h": 480, "fx": 481.2, "fy": 480.0, "cx": 319.5, "cy": 239.5, "scale": 5000}


class LayoutError(Exception):
    pass


def numbered(folder, prefix, suffix):
    """{number: file name} of folder's files named prefix<digits>suffix."""
    pattern = re.compile(re.escape(prefix) + r"(\d+)" + re.escape(suffix) + r"$")
    found = {}
    if os.path.isdir(folder):
        for name in os.listdir(folder):
            m = pattern.match(name)
            if m and os.path.isfile(os.path.join(folder, name)):
                found[int(m.group(1))] = name
    return found


def data_lines(path):
    """The lines of a text file that are neither blank nor '#' comments, split into words."""
    with open(path, encoding="utf-8", errors="replace") as f:
        return [line.split() for line in f if line.strip() and not line.lstrip().startswith("#")]


def missing_list(paths, limit=5):
    shown = ", ".join(paths[:limit])
    return shown + (" and %d more" % (len(paths) - limit) if len(paths) > limit else "")


def check_replica(seq, root):
    results = os.path.join(seq, "results")
    traj = os.path.join(seq, "traj.txt")
    if not os.path.isdir(results):
        raise LayoutError("no folder %s" % results)
    if not os.path.isfile(traj):
        raise LayoutError("no file %s" % traj)
    frames = numbered(results, "frame", ".jpg")
    if not frames:
        raise LayoutError("%s holds no frame%%06d.jpg images" % results)
    depths = numbered(results, "depth", ".png")
    missing = ["depth%06d.png" % n for n in sorted(frames) if n not in depths]
    if missing:
        raise LayoutError("%s lacks the depth images of %d frames: %s" % (results, len(missing), missing_list(missing)))
    poses = data_lines(traj)
    if len(poses) <= max(frames):
        raise LayoutError("%s holds %d poses, frame%06d.jpg needs %d" % (traj, len(poses), max(frames), max(frames) + 1))
    bad = [str(i + 1) for i, words in enumerate(poses) if len(words) != 16]
    if bad:
        raise LayoutError("%s: lines without 16 numbers (a row-major 4x4): %s" % (traj, missing_list(bad)))
    if not any(os.path.isfile(os.path.join(d, "cam_params.json")) for d in (seq, root)):
        raise LayoutError("no cam_params.json in %s or %s" % (seq, root))
    return "%d frames" % len(frames)


def check_file_list(seq, list_name):
    path = os.path.join(seq, list_name)
    if not os.path.isfile(path):
        raise LayoutError("no file %s" % path)
    entries = data_lines(path)
    if not entries:
        raise LayoutError("%s lists no images" % path)
    bad = [str(i + 1) for i, words in enumerate(entries) if len(words) != 2]
    if bad:
        raise LayoutError('%s: entries that are not "timestamp path": %s' % (path, missing_list(bad)))
    missing = [words[1] for words in entries if not os.path.isfile(os.path.join(seq, words[1]))]
    if missing:
        raise LayoutError("%s lists %d files that are not there: %s" % (path, len(missing), missing_list(missing)))
    return len(entries)


def check_tum(seq):
    rgb = check_file_list(seq, "rgb.txt")
    depth = check_file_list(seq, "depth.txt")
    gt = "groundtruth.txt" if os.path.isfile(os.path.join(seq, "groundtruth.txt")) else "no groundtruth.txt"
    return "%d colour and %d depth images, %s" % (rgb, depth, gt)


def icl_images(seq):
    for ext in (".jpg", ".png"):
        found = numbered(os.path.join(seq, "image"), "", ext)
        if found:
            return found
    return {}


def check_icl(seq):
    images = icl_images(seq)
    if not images:
        raise LayoutError("%s holds no %%05d.jpg or %%05d.png images" % os.path.join(seq, "image"))
    missing = [os.path.splitext(name)[0] + ".png" for name in images.values()
               if not os.path.isfile(os.path.join(seq, "depth", os.path.splitext(name)[0] + ".png"))]
    if missing:
        raise LayoutError("%s lacks the depth images of %d frames: %s"
                          % (os.path.join(seq, "depth"), len(missing), missing_list(missing)))
    log = os.path.join(seq, "trajectory.log")
    if not os.path.isfile(log):
        raise LayoutError("no file %s" % log)
    lines = data_lines(log)
    if len(lines) != 5 * len(images):
        raise LayoutError("%s holds %d lines, %d frames need %d (5 per pose)" % (log, len(lines), len(images), 5 * len(images)))
    if not os.path.isfile(os.path.join(seq, "cam_params.json")):
        raise LayoutError("no file %s" % os.path.join(seq, "cam_params.json"))
    return "%d frames" % len(images)


def find_dir(tree, file_name):
    hits = sorted(root for root, _, files in os.walk(tree) if file_name in files)
    if len(hits) != 1:
        where = "none" if not hits else ", ".join(hits)
        raise LayoutError("expected one folder holding %s in the archive, found %s" % (file_name, where))
    return hits[0]


def quaternion_matrix_rows(tx, ty, tz, qx, qy, qz, qw):
    n = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    if not n > 0:
        raise LayoutError("a zero quaternion")
    x, y, z, w = qx / n, qy / n, qz / n, qw / n
    r = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    t = [tx, ty, tz]
    return [r[i] + [t[i]] for i in range(3)] + [[0.0, 0.0, 0.0, 1.0]]


def convert_icl(src, gt_path, dest):
    """src: rgb/N.png, depth/N.png, associations.txt ("N depth/N.png N rgb/N.png" per line);
    gt_path: "N tx ty tz qx qy qz qw" per line (camera-to-world, N the frame number).
    Writes dest/image/%05d.png, dest/depth/%05d.png (the same files, renamed), an Open3D
    trajectory.log (one pose per image, in order), cam_params.json and groundtruth.txt (the
    original TUM-format ground truth). Frames without a ground-truth pose are left out, since the
    icl reader pairs images and poses by order."""
    assoc = os.path.join(src, "associations.txt")
    if not os.path.isfile(assoc):
        raise LayoutError("no associations.txt in the archive (looked in %s)" % src)
    poses = {}
    for i, words in enumerate(data_lines(gt_path)):
        if len(words) != 8:
            raise LayoutError('%s:%d: expected "timestamp tx ty tz qx qy qz qw"' % (gt_path, i + 1))
        values = [float(v) for v in words]
        if not all(math.isfinite(v) for v in values):
            raise LayoutError("%s:%d: a value that is not finite" % (gt_path, i + 1))
        poses[int(round(values[0]))] = values[1:]
    frames = []
    for i, words in enumerate(data_lines(assoc)):
        rgb = [w for w in words if w.startswith("rgb/")]
        depth = [w for w in words if w.startswith("depth/")]
        if len(rgb) != 1 or len(depth) != 1:
            raise LayoutError("%s:%d: expected one rgb/ and one depth/ file" % (assoc, i + 1))
        m = re.match(r"rgb/(\d+)\.png$", rgb[0])
        if not m:
            raise LayoutError("%s:%d: %s is not rgb/<number>.png" % (assoc, i + 1, rgb[0]))
        frames.append((int(m.group(1)), rgb[0], depth[0]))
    frames.sort()
    missing = [p for _, r, d in frames for p in (r, d) if not os.path.isfile(os.path.join(src, p))]
    if missing:
        raise LayoutError("associations.txt lists %d files the archive lacks: %s" % (len(missing), missing_list(missing)))
    kept = [f for f in frames if f[0] in poses]
    if not kept:
        raise LayoutError("no frame of associations.txt has a pose in %s" % gt_path)

    os.makedirs(os.path.join(dest, "image"))
    os.makedirs(os.path.join(dest, "depth"))
    log_lines = []
    for k, (number, rgb, depth) in enumerate(kept):
        name = "%05d.png" % number
        os.rename(os.path.join(src, rgb), os.path.join(dest, "image", name))
        os.rename(os.path.join(src, depth), os.path.join(dest, "depth", name))
        log_lines.append("%d %d %d" % (k, k, k + 1))
        for row in quaternion_matrix_rows(*poses[number]):
            log_lines.append(" ".join(repr(v) for v in row))
    with open(os.path.join(dest, "trajectory.log"), "w") as f:
        f.write("\n".join(log_lines) + "\n")
    with open(os.path.join(dest, "cam_params.json"), "w") as f:
        json.dump({"camera": ICL_CAMERA}, f, indent=2)
        f.write("\n")
    shutil.copyfile(gt_path, os.path.join(dest, "groundtruth.txt"))
    dropped = len(frames) - len(kept)
    return "%d frames%s" % (len(kept), " (%d without a ground-truth pose left out)" % dropped if dropped else "")


def main(argv):
    try:
        if argv[:2] == ["check", "replica"] and len(argv) == 4:
            print(check_replica(argv[2], argv[3]))
        elif argv[:2] == ["check", "tum"] and len(argv) == 3:
            print(check_tum(argv[2]))
        elif argv[:2] == ["check", "icl"] and len(argv) == 3:
            print(check_icl(argv[2]))
        elif argv[:1] == ["find-dir"] and len(argv) == 3:
            print(find_dir(argv[1], argv[2]))
        elif argv[:1] == ["convert-icl"] and len(argv) == 4:
            print(convert_icl(argv[1], argv[2], argv[3]))
        else:
            sys.stderr.write(__doc__)
            return 2
    except (LayoutError, OSError, ValueError) as e:
        sys.stderr.write("%s\n" % e)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
