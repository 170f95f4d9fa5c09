#!/usr/bin/env bash
# One command from a fresh Debian 12 machine to a result: installs what is missing, builds
# build/ in Release, generates a demo sequence and runs SLAM on it (fast CPU profile), then
# prints the metrics table. Usage: scripts/run_demo.sh [frames] [width] [height]
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
FRAMES="${1:-150}"
WIDTH="${2:-640}"
HEIGHT="${3:-360}"

install_missing_packages
configure_and_build

BIN="$BUILD_DIR/bin"
DEMO_ROOT="$HIERSLAM_ROOT/data/demo"
OUT="$HIERSLAM_ROOT/runs/demo"
echo "[hierslam] generating $FRAMES frames of ${WIDTH}x${HEIGHT} into $DEMO_ROOT/room0"
# A fresh folder: frames left by an earlier, longer demo would not match the new trajectory.
rm -rf "$DEMO_ROOT/room0"
"$BIN/hierslam_synth" --out "$DEMO_ROOT" --seq room0 --frames "$FRAMES" --width "$WIDTH" --height "$HEIGHT" --seed 1
echo "[hierslam] SLAM on it with configs/replica_fast.json"
rm -rf "$OUT"
"$BIN/hierslam_run" --dataset replica --data-root "$DEMO_ROOT" --seq room0 \
  --config "$HIERSLAM_ROOT/configs/replica_fast.json" --out "$OUT"
echo "[hierslam] look at: $OUT/trajectory.png and $OUT/renders/ (input | render | input depth | render depth)"
