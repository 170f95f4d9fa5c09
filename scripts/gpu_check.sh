#!/usr/bin/env bash
# The checks to run on a machine with a Vulkan GPU, in one go: builds build/ in Release, runs
# the Vulkan tests, times the rasterizer and the mapping and tracking loops at 1200x680 on both
# backends, runs a 50-frame generated SLAM sequence on the Vulkan backend, and prints one JSON
# summary on the last line (also written to build/gpu_check.json).
#
# Usage: scripts/gpu_check.sh [--size WxH] [--frames N] [--device SELECTOR]
#   --size     resolution of the timings and the sequence (default 1200x680)
#   --frames   frames of the SLAM run (default 50)
#   --device   Vulkan device selector, passed as --backend vulkan:<selector> (default: the
#              first discrete GPU, as the backend picks it)
# HIERSLAM_BUILD_DIR picks another build folder. Each step has its own time limit, so that the
# whole script stays within about 8 minutes on a GPU; a step that fails or runs out of time is
# reported in the summary and the others still run. Nothing here needs a GPU to work: on
# lavapipe it runs too, slowly (use a small --size there).
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

SIZE=1200x680
FRAMES=50
DEVICE=""
while [ $# -gt 0 ]; do
  case "$1" in
    --size) SIZE="$2"; shift 2 ;;
    --frames) FRAMES="$2"; shift 2 ;;
    --device) DEVICE="$2"; shift 2 ;;
    *) echo "gpu_check.sh: unknown argument '$1' (see the header of this script)" >&2; exit 2 ;;
  esac
done
if ! [[ "$SIZE" =~ ^([0-9]+)x([0-9]+)$ ]]; then
  echo "gpu_check.sh: --size must be WxH, got '$SIZE'" >&2; exit 2
fi
W="${BASH_REMATCH[1]}"; H="${BASH_REMATCH[2]}"
VK="vulkan${DEVICE:+:$DEVICE}"

OUT="$BUILD_DIR/gpu_check"  # build/ unless HIERSLAM_BUILD_DIR says otherwise (common.sh)
install_missing_packages
START=$(date +%s)
mkdir -p "$BUILD_DIR"
configure_and_build > "$BUILD_DIR/gpu_check_build.log" 2>&1 || { tail -30 "$BUILD_DIR/gpu_check_build.log"; exit 1; }
BUILD_S=$(( $(date +%s) - START ))
rm -rf "$OUT"; mkdir -p "$OUT"
BIN="$BUILD_DIR/bin"

# step NAME LIMIT_S COMMAND...: runs it with a time limit, output in $OUT/NAME.log.
declare -A STATUS SECONDS_OF
step() {
  local name="$1" limit="$2"; shift 2
  local t0; t0=$(date +%s)
  echo "[gpu_check] $name (at most ${limit} s)" >&2
  if timeout "$limit" "$@" > "$OUT/$name.log" 2>&1; then STATUS[$name]=ok
  elif [ $? -eq 124 ]; then STATUS[$name]=timeout
  else STATUS[$name]=failed; fi
  SECONDS_OF[$name]=$(( $(date +%s) - t0 ))
}

# What the machine has (either tool may be absent), and whether the backend opens the device.
step device 30 bash -c 'nvidia-smi -L 2>/dev/null; vulkaninfo --summary 2>/dev/null | grep -E "deviceName|driverName|deviceType"; true'
step open_device 60 "$BIN/hierslam_bench" raster --width 64 --height 48 --backend "$VK" --repeat 1
step ctest_vulkan 150 ctest --test-dir "$BUILD_DIR" -R vulkan --output-on-failure
step raster 90 "$BIN/hierslam_bench" raster --width "$W" --height "$H" --backend "cpu,$VK" --repeat 5
step loops 120 "$BIN/hierslam_bench" loops --width "$W" --height "$H" --backend "cpu,$VK" --iterations 5 \
  --tracking-iterations 5 --repeat 2 --config "$HIERSLAM_ROOT/configs/replica_fast.json"
step synth 60 "$BIN/hierslam_synth" --out "$OUT/data" --seq room0 --frames "$FRAMES" --width "$W" \
  --height "$H" --seed 1 --quiet
step slam 150 "$BIN/hierslam_run" --dataset replica --data-root "$OUT/data" --seq room0 \
  --config "$HIERSLAM_ROOT/configs/replica_fast.json" --backend "$VK" --out "$OUT/run" --quiet

# The summary: each step's status and seconds, the JSON lines the benchmarks printed, the run's
# metrics.
summary() {
  python3 - "$OUT" "$BUILD_S" "$SIZE" "$FRAMES" "$VK" "$@" <<'EOF'
import json, os, sys
out, build_s, size, frames, vk = sys.argv[1:6]
steps = {}
for item in sys.argv[6:]:
    name, status, seconds = item.split(":")
    steps[name] = {"status": status, "seconds": int(seconds)}
def json_lines(name):
    path = os.path.join(out, name + ".log")
    rows = []
    if os.path.exists(path):
        for line in open(path, encoding="utf-8", errors="replace"):
            line = line.strip()
            if line.startswith("{"):
                try:
                    rows.append(json.loads(line))
                except ValueError:
                    pass
    return rows
device_log = os.path.join(out, "device.log")
device = " | ".join(l.strip() for l in open(device_log, errors="replace") if l.strip()) if os.path.exists(device_log) else ""
metrics_path = os.path.join(out, "run", "metrics.json")
metrics = json.load(open(metrics_path)) if os.path.exists(metrics_path) else None
summary = {"size": size, "frames": int(frames), "backend": vk, "build_seconds": int(build_s),
           "device": device, "steps": steps, "raster": json_lines("raster"),
           "loops": json_lines("loops"),
           "slam": None if metrics is None else {k: metrics.get(k) for k in (
               "ate_rmse_cm", "psnr_db", "depth_l1_cm", "seconds_per_frame",
               "tracking_renders_per_frame", "tracking_ms_per_iter", "mapping_ms_per_iter",
               "num_gaussians", "peak_rss_mb")}}
text = json.dumps(summary)
open(os.path.join(os.path.dirname(out), "gpu_check.json"), "w").write(text + "\n")
print(text)
EOF
}
args=()
for name in device open_device ctest_vulkan raster loops synth slam; do args+=("$name:${STATUS[$name]}:${SECONDS_OF[$name]}"); done
summary "${args[@]}"
