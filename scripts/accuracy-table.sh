#!/usr/bin/env bash
# Held-out accuracy rows for docs/tracking.md: synth (SIZE, default 640x480 as issue 11 asks;
# MakeHuman body, real image background, 5 empty leading frames) -> track (the demo's settings,
# data/track/c2f.json, Embree; working size half the input, c2f's coarse stages at 0.45 of it) -> eval, per motion and number of
# views. Every motion is sampled at 30 frames/s of its true rate, 15 frames (0.5 s): the 120 Hz
# files every 4th frame, the 60 Hz ones (the CC_Base walk; the salsa, whose header says 120 Hz) every
# 2nd; FPS=15 samples every motion at 15 frames/s (every 8th / 4th frame: 1 s, twice the motion
# between frames).
# Usage: [SIZE=WxH] scripts/accuracy-table.sh [OUT [TRACK_ARGS...]] (default /tmp/hypotrack-accuracy);
# TRACK_ARGS go to every track command after the demo settings (e.g. --foreground-at input). HYPOTRACK
# names another binary (default build/hypotrack).
set -euo pipefail
cd "$(dirname "$0")/.."
hypotrack=${HYPOTRACK:-./build/hypotrack}
out=${1:-/tmp/hypotrack-accuracy}
size=${SIZE:-640x480}
coarse="$((${size%x*} * 9 / 40))x$((${size#*x} * 9 / 40))"   # 0.45 of the working size: 144x108 at 640x480
case ${FPS:-30} in 30) s120=4 s60=2 ;; 15) s120=8 s60=4 ;; *) echo "accuracy-table: FPS must be 30 or 15" >&2; exit 2 ;; esac
extra=("${@:2}")
run() {  # name bvh frames views
  local d="$out/$1-$4v"; rm -rf "$d"; mkdir -p "$d"
  "$hypotrack" synth --bvh "$2" --frames "$3" --cameras "$4" --size "$size" --empty-frames 5 --noise 2 \
    --background data/frames/pose2sim_cam01_f030.jpg --out "$d/synth" > /dev/null 2>&1
  local videos=(); for k in $(seq 1 "$4"); do videos+=("$d/synth/cam$k.mp4"); done
  "$hypotrack" track --video "${videos[@]}" --calib "$d/synth/calib.yaml" --init-bvh "$d/synth/truth.bvh:5" \
    --frames 5: --empty-frames 5 --backend embree --config data/track/likelihood.yaml --optimizer c2f \
    --optimizer-options "$(cat data/track/c2f.json)" --coarse-work-size "$coarse" --fit-shape --no-overlays "${extra[@]}" --out "$d/track" --json > "$d/track.json" 2> /dev/null
  "$hypotrack" eval --truth "$d/synth" --estimate "$d/track" --json | python3 -c "import json,sys; d=json.load(sys.stdin); \
print('| $1 | $4 | %d | %.1f | %.1f | %.1f |' % (d['frames'], d['mpjpe_mm'], d['pa_mpjpe_mm'], max(d['per_frame_mm'])))"
}
echo "| motion | views | frames | MPJPE mm | PA-MPJPE mm | worst frame mm |"
echo "|---|---|---|---|---|---|"
for v in 4 1; do
  run salsa data/mocap/cmu_60_12_salsa_lead_scaled.bvh "400:$((400 + 15 * s60)):$s60" "$v"
  run jumps data/mocap/cmu_01_01_forward_jumps.bvh "300:$((300 + 15 * s120)):$s120" "$v"
  run walk_iclone data/mocap/cmu_02_01_walk_iclone.bvh "40:$((40 + 15 * s60)):$s60" "$v"
done
