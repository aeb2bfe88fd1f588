#!/usr/bin/env bash
# Accuracy rows for docs/tracking.md: synth (SIZE, default 640x480; MakeHuman body over a
# background) -> track (its defaults) -> eval, per motion, start frame and number of views.
# Every motion is sampled at 30 frames/s of its true rate: the 120 Hz files every 4th frame, the
# 60 Hz ones (the CC_Base walk; the salsa, whose header says 120 Hz) every 2nd; FPS=15 samples at
# 15 frames/s (every 8th / 4th frame). Each clip is synthesised once with 4 cameras on a ring
# (synth --cameras 4) and tracked from each camera set of VIEWS (default "1,2,3,4 1,2 1": all four
# views, two at right angles, one; track --cameras), so every row sees the same images. SEEDS
# (default "1") tracks each camera set once per tracker seed and, for more than one, adds a row of
# the means, the worst frame of all and the mean frames/s. Every motion but "walk" is held out: the
# settings were tuned on data/mocap/cmu_131_01_start_walk_stop.bvh alone.
# Conditions, by default the held-out table's (a still real image behind the person, 5 empty
# leading frames, 15 frames from each motion's first start); USER_CONDITIONS=1 gives a user's
# instead: the moving street video behind the person (../shared/data/video/opencv/vtest.avi), no empty frame,
# 50 frames from each of the motion's starts, seeds 1 2 3. Each is also an environment variable:
#   BACKGROUND (a video or image), EMPTY (leading empty frames), FRAMES (per clip), STARTS=all.
# MOTIONS (default "salsa jumps walk_iclone", the held-out motions) picks some of them; "walk" is
# the tuning walk (data/mocap/cmu_131_01_start_walk_stop.bvh, starts 600 700 500), never by default.
# FROM_TRUTH=1 starts every frame's search from its true pose (track --search-from-truth --truth):
# the rows are then how far the likelihood's peak lies from the truth (docs/tracking.md). INIT=1
# gives no first pose: track starts itself (init finds the skeleton and the pose, docs/init.md)
# instead of starting from the true pose and skeleton.
# Usage: [USER_CONDITIONS=1] [SIZE=WxH] [VIEWS=...] [SEEDS=...] [MOTIONS=...] [FROM_TRUTH=1] [INIT=1] scripts/accuracy-table.sh [OUT [TRACK_ARGS...]]
# (default OUT /tmp/hypotrack-accuracy); TRACK_ARGS go to every track command. HYPOTRACK names
# another binary (default build/hypotrack).
set -euo pipefail
cd "$(dirname "$0")/.."
hypotrack=${HYPOTRACK:-./build/hypotrack}
out=${1:-/tmp/hypotrack-accuracy}
size=${SIZE:-640x480}
case ${FPS:-30} in 30) s120=4 s60=2 ;; 15) s120=8 s60=4 ;; *) echo "accuracy-table: FPS must be 30 or 15" >&2; exit 2 ;; esac
read -r -a camera_sets <<< "${VIEWS:-1,2,3,4 1,2 1}"
if [[ ${USER_CONDITIONS:-0} == 1 ]]; then
  : "${BACKGROUND:=../shared/data/video/opencv/vtest.avi}" "${EMPTY:=0}" "${FRAMES:=50}" "${SEEDS:=1 2 3}" "${STARTS:=all}"
fi
background=${BACKGROUND:-data/frames/pose2sim_cam01_f030.jpg}
empty=${EMPTY:-5}
count=${FRAMES:-15}
[[ -e $background ]] || { echo "accuracy-table: no background $background" >&2; exit 1; }
read -r -a seeds <<< "${SEEDS:-1}"
for m in ${MOTIONS:-}; do
  [[ " salsa jumps walk_iclone walk " == *" $m "* ]] || { echo "accuracy-table: MOTIONS: no motion '$m' (salsa, jumps, walk_iclone, walk)" >&2; exit 2; }
done
extra=("${@:2}")
run() {  # name bvh frames
  local d="$out/$1"; rm -rf "$d"; mkdir -p "$d"
  "$hypotrack" synth --bvh "$2" --frames "$3" --cameras 4 --size "$size" --empty-frames "$empty" --noise 2 \
    --background "$background" --out "$d/synth" > /dev/null 2>&1
  local empty_args=()
  (( empty > 0 )) && empty_args=(--empty-frames "$empty")
  local cameras seed frames mpjpe pa worst fps from_truth=()
  [[ ${FROM_TRUTH:-0} == 1 ]] && from_truth=(--truth "$d/synth/truth.bvh" --search-from-truth)
  local start=(--init-bvh "$d/synth/truth.bvh:$empty")
  [[ ${INIT:-0} == 1 ]] && start=()
  for cameras in "${camera_sets[@]}"; do
    local videos=() k rows=()
    for k in ${cameras//,/ }; do videos+=("$d/synth/cam$k.mp4"); done
    for seed in "${seeds[@]}"; do
      local t="$d/track-cam${cameras//,/}-seed$seed"
      "$hypotrack" track --video "${videos[@]}" --calib "$d/synth/calib.yaml" --cameras "$cameras" "${start[@]}" \
        --frames "$empty:" "${empty_args[@]}" --no-overlays --seed "$seed" \
        "${from_truth[@]}" "${extra[@]}" --out "$t" --json > "$t.json" 2> /dev/null
      local truth="$d/synth"
      if [[ ${INIT:-0} == 1 ]]; then   # init may start later than the clip: the truth of the frames tracked
        truth="$t/truth-tracked.jsonl"
        python3 -c "import json,sys; f={json.loads(l)['frame'] for l in open(sys.argv[1])}; \
sys.stdout.writelines(l for l in open(sys.argv[2]) if json.loads(l)['frame'] in f)" "$t/frames.jsonl" "$d/synth/markers.jsonl" > "$truth"
      fi
      rows+=("$("$hypotrack" eval --truth "$truth" --estimate "$t" --json | python3 -c "import json,sys; d=json.load(sys.stdin); \
s=json.load(open('$t/summary.json')); \
print('%d %.1f %.1f %.1f %.1f %.2f %.0f %.0f' % (d['frames'], d['mpjpe_mm'], d['root_aligned_mpjpe_mm'], d['pa_mpjpe_mm'], max(d['per_frame_mm']), s['frames_per_second'], s['hypotheses_per_frame'], s['rendered_per_frame']))")")
      read -r frames mpjpe root pa worst fps hyps rendered <<< "${rows[-1]}"
      echo "| $1 | $cameras | $seed | $frames | $mpjpe | $root | $pa | $worst | $fps | $hyps | $rendered |"
    done
    if (( ${#seeds[@]} > 1 )); then
      printf '%s\n' "${rows[@]}" | python3 -c "import sys; r=[list(map(float, l.split())) for l in sys.stdin]; n=len(r); \
print('| $1 | $cameras | mean of %d | %d | %.1f | %.1f | %.1f | %.1f | %.2f | %.0f | %.0f |' % (n, r[0][0], sum(x[1] for x in r)/n, sum(x[2] for x in r)/n, sum(x[3] for x in r)/n, max(x[4] for x in r), sum(x[5] for x in r)/n, sum(x[6] for x in r)/n, sum(x[7] for x in r)/n))"
    fi
  done
}
echo "| motion | cameras | seed | frames | MPJPE mm | root-aligned mm | PA-MPJPE mm | worst frame mm | frames/s | hypotheses/frame | rendered/frame |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
# Each motion from its first start (and with STARTS=all from every start), `count` frames.
clip() {  # name bvh step start...
  local name=$1 bvh=$2 step=$3 start; shift 3
  [[ " ${MOTIONS:-salsa jumps walk_iclone} " == *" $name "* ]] || return 0   # the tuning walk only when named
  [[ ${STARTS:-first} == all ]] || set -- "$1"
  for start in "$@"; do
    run "$name@$start" "$bvh" "$start:$((start + count * step)):$step"
  done
}
clip salsa data/mocap/cmu_60_12_salsa_lead_scaled.bvh "$s60" 400 800 1200
clip jumps data/mocap/cmu_01_01_forward_jumps.bvh "$s120" 300 1200 2000
clip walk_iclone data/mocap/cmu_02_01_walk_iclone.bvh "$s60" 40 70
clip walk data/mocap/cmu_131_01_start_walk_stop.bvh "$s120" 600 700 500
