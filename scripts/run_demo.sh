#!/usr/bin/env bash
# One command from a fresh Debian 12 machine to a result: installs what is missing, builds
# build/ in Release, generates a demo sequence and runs the main job on it.
# Until the SLAM loop lands, the main job renders the generated scene from a map seeded at its
# first frame (hierslam_render) and times the rasterizer (hierslam_bench raster).
# Usage: scripts/run_demo.sh [frames] [width] [height]
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
FRAMES="${1:-100}"
WIDTH="${2:-600}"
HEIGHT="${3:-340}"

install_missing_packages
mkdir -p "$BUILD_DIR"
configure_and_build

BIN="$BUILD_DIR/bin"
DEMO_ROOT="$HIERSLAM_ROOT/data/demo"
OUT="$HIERSLAM_ROOT/runs/demo-render"
echo "[hierslam] generating $FRAMES frames of ${WIDTH}x${HEIGHT} into $DEMO_ROOT/room0"
"$BIN/hierslam_synth" --out "$DEMO_ROOT" --seq room0 --frames "$FRAMES" --width "$WIDTH" --height "$HEIGHT" --seed 1
echo "[hierslam] rendering the sequence from the map of its first frame"
"$BIN/hierslam_render" --dataset replica --data-root "$DEMO_ROOT" --seq room0 --out "$OUT"
echo "[hierslam] timing the rasterizer on a 1200x680 first-frame map (medians of 5)"
"$BIN/hierslam_bench" raster --width 1200 --height 680 --repeat 5
echo "[hierslam] renders: $OUT/renders/ (input | render | input depth | render depth)"
