#!/usr/bin/env bash
# The hostile run (docs/hardening.md, "Hostile run"): some 1,600 bad invocations of every
# command and subcommand of build/hypotrack (it builds nothing), each under `timeout 60` and
# `ulimit -v 6000000` (16000000 for the few that run MoveNet in Node), each classified: refused
# (exit 1 or 2, one clean `hypotrack: error:` line last), accepted (exit 0, outputs free of
# nan/inf), crash (a signal, exit >= 128 or 3), hang, blow-up (bad_alloc or the memory cap),
# data loss (a file it did not name as its output changed, vanished or appeared) or misleading
# (exit 0 with nan/inf/"Success", or a refusal ending in "Success"); unclean is a refusal whose
# last line is not such a line or holds raw bytes.
#   scripts/hostile-run.sh OUT [SECTION...]    OUT/results.tsv: one row a case; the counts per
#                                              section and class on stdout
# SECTIONs (default all): paths numbers yaml json records checkpoints videos outputs interrupts
# keypoints reproject keypoint-folders trc init. The keypoint and init sections need the
# detector's Node packages (HYPOTRACK_KEYPOINTS=DIR: another keypoints/ folder that has them).
# Root mounts two small tmpfs (read-only, 64 KiB) for the output cases; elsewhere they are skipped.
set -uo pipefail
[[ $# -ge 1 ]] || { echo "usage: $0 OUT [SECTION...]" >&2; exit 2; }
root=$(cd "$(dirname "$0")/.." && pwd)
H=${HYPOTRACK:-$root/build/hypotrack}   # HYPOTRACK=FILE: another binary (a copy, so a rebuild cannot change it mid-run)
[[ -x $H ]] || { echo "hostile-run: $H missing; build it first (scripts/build.sh hypotrack)" >&2; exit 2; }
mkdir -p "$1" && OUT=$(cd "$1" && pwd)
shift
SECTIONS=" $* "
want() { [[ $SECTIONS == "  " || $SECTIONS == *" $1 "* ]] && SECTION=$1; }   # the cases after it are SECTION's
SECTION=base
W=$OUT/work
renice -n 10 $$ >/dev/null 2>&1 || true
unmount() { for m in "$W/ro" "$W/small"; do mountpoint -q "$m" 2>/dev/null && umount "$m"; done; return 0; }
trap unmount EXIT
unmount
rm -rf "$W" && mkdir -p "$W"/{base,prot,h,o}
export HOME=$W/home   # info --calibrate's cache, and nothing of the user's
mkdir -p "$HOME"
say() { echo "hostile-run: $*" >&2; }
TIMEOUT=$(command -v timeout)   # by its path: a case may set PATH

# --- the valid base (protected: checksummed around every case) ---------------------------------
B=$W/base
cp "$root/data/mocap/cmu_131_01_start_walk_stop.bvh" "$B/walk.bvh"
cp "$root/data/calib/pose2sim.yaml" "$B/calib.yaml"
cp "$root/data/calib/pose2sim_Calib.qca.txt" "$B/calib.qca.txt"
cp "$root/data/body/cgspeed.yaml" "$B/body.yaml"
cp "$root/data/likelihood/default.yaml" "$B/likelihood.yaml"
say "making the base: a 2-view 160x120 synth clip, a track of it, a batch, a prior"
base() { "$H" "$@" >/dev/null 2>"$W/base.err" || { say "base step failed: $*"; cat "$W/base.err" >&2; exit 1; }; }
base synth --bvh "$B/walk.bvh" --frames 600:616:2 --cameras 2 --size 160x120 --empty-frames 2 --out "$B/synth"
S=$B/synth
VIDS=("$S/cam1.mp4" "$S/cam2.mp4")
# Cheap track options: every track case adds them (or their hostile variant). No keypoint cue
# (MoveNet's Node cannot start under the cases' address-space cap): the keypoint sections test it.
TRACK0=(track --video "${VIDS[@]}" --calib "$S/calib.yaml" --init-bvh "$S/truth.bvh:2" --frames 2:5 --empty-frames 2
        --optimizer pso --optimizer-options '{"particles": 4, "generations": 1}' --work-size 40x30 --backend embree
        --no-overlays --no-fit-shape)
TRACK=("${TRACK0[@]}" --keypoints none)
base "${TRACK[@]}" --out "$B/track"
cat >"$B/manifest.yaml" <<EOF
defaults: {optimizer: pso, optimizer-options: {particles: 4, generations: 1}, backend: embree, work-size: 40x30,
           empty-frames: 2, fit-shape: false, overlays: false, seed: 1, keypoints: none}
sequences:
  - {name: walk, videos: [synth/cam1.mp4, synth/cam2.mp4], calib: synth/calib.yaml, init: "synth/truth.bvh:2", frames: "2:6"}
EOF
base batch "$B/manifest.yaml" --out "$B/batch"
base prior learn "$B/walk.bvh" --frames 0:400 --out "$B/prior.yaml"
base bench --width 32 --height 32 --batch 4 --views 1 --backend embree --repeat 1 --naive-hypotheses 32 --bvh "$B/walk.bvh" --out "$B/bench.json"
# A clip's keypoints (MoveNet in Node, a few seconds), for the keypoint sections only.
if want keypoints || want reproject || want keypoint-folders || want init; then
  base keypoints --video "${VIDS[@]}" --frames 0:6 --out "$B/keypoints"
fi
# init needs a person MoveNet finds in two views and a clip whose median is the scene: 20 frames
# of forward jumps at 320x240 before a photograph, two of four cameras, and their keypoints.
if want init; then
  base synth --bvh "$root/data/mocap/cmu_01_01_forward_jumps.bvh" --frames 300:380:4 --cameras 4 --size 320x240 \
    --background "$root/data/frames/pose2sim_cam01_f030.jpg" --out "$B/jumps"
  base keypoints --video "$B/jumps/cam1.mp4" "$B/jumps/cam2.mp4" --frames 0:4 --out "$B/jumps-keypoints"
fi
# Sentinels: a folder of someone else's files, a plain file, and copies for output-is-input cases.
P=$W/prot
mkdir -p "$P/foreign" && echo "not hypotrack's" >"$P/foreign/keep.txt"
echo "a file" >"$P/file.txt"
cp "$B/walk.bvh" "$P/in.bvh" && ln -s in.bvh "$P/in-link.bvh" && ln "$P/in.bvh" "$P/in-hard.bvh"
cp "$B/calib.qca.txt" "$P/in.qca.txt"
cp "$B/bench.json" "$P/bench.json"
cp "$S/cam1.mp4" "$P/cam1.mp4"

# --- hostile files (not checksummed: FIFOs and devices cannot be) ------------------------------
h=$W/h
mkdir -p "$h/dir" "$h/%s%n" "$h/%s%n/x"
mkfifo "$h/fifo"
ln -s loop-b "$h/loop-a" && ln -s loop-a "$h/loop-b"
truncate -s 200M "$h/sparse"
{ head -c 3000 /dev/urandom; printf '\0\0\0'; head -c 3000 /dev/urandom; } >"$h/binary"
: >"$h/empty"
cp "$B/walk.bvh" "$h/%s%n.bvh"
long=$(printf 'x%.0s' {1..300})
odd=$h/$'odd\x01\xff\nname'
cp "$B/walk.bvh" "$odd"
BADPATHS=("$h/none" "$h/%s%n%x.bvh" "$h/dir" "$h/%s%n" /dev/zero /dev/urandom /dev/null "$h/fifo" "$h/loop-a"
          "$h/sparse" "$h/binary" "$h/empty" "$h/$long" "$odd")
FEWPATHS=(/dev/zero "$h/fifo" "$h/sparse" "$h/binary" "$h/%s%n")   # for the readers after each command's first
unreadable=""
if [[ $(id -u) -eq 0 ]] && setpriv --reuid=65534 --regid=65534 --clear-groups test -x "$H" 2>/dev/null; then
  # Root reads through permission bits: the unreadable case runs as nobody, who may write $W/o.
  unreadable=$h/unreadable
  cp "$B/walk.bvh" "$unreadable" && chmod 000 "$unreadable" && chmod 777 "$W/o"
fi
# Tiny file systems for the output cases (root only).
mounted=0
if [[ $(id -u) -eq 0 ]]; then
  mkdir -p "$W/ro" "$W/small"
  mount -t tmpfs -o size=1m,ro tmpfs "$W/ro" 2>/dev/null && mount -t tmpfs -o size=64k tmpfs "$W/small" 2>/dev/null && mounted=1
fi

# --- running and classifying one case ------------------------------------------------------------
results=$OUT/results.tsv
printf 'case\tcommand\texit\tclass\tlast stderr line\tsection\n' >"$results"
record_case() { printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$@" "$SECTION" >>"$results"; }   # CASE COMMAND EXIT CLASS LAST
n=0
# The devices cases write to are part of it: a rename over /dev/full would make it a plain file.
snapshot() { (stat -c '%n %F' /dev/null /dev/full /dev/zero; cd "$W" && find base prot \( -type f -o -type l -o -type d \) -printf '%y %p\n' | LC_ALL=C sort &&
              find base prot -type f -print0 | LC_ALL=C sort -z | xargs -0 -r md5sum); }
shown() { local s; s=$(printf '%q ' "$@"); s=${s//"$W"/W}; printf '%s' "${s% }"; }
one_line() { tr '\t\r' '  ' | LC_ALL=C sed 's/[^[:print:]]/?/g' | cut -c1-400; }

# The class of the case just run: $1 exit status, $2 stderr, $3 stdout, $4 data-loss note, $5... outputs.
classify() {
  local rc=$1 err=$2 out=$3 loss=$4; shift 4
  local last; last=$(tail -n 1 "$err")
  if [[ -n $loss ]]; then echo "data-loss"; return; fi
  if [[ $rc -eq 124 || $rc -eq 137 ]]; then echo "hang"; return; fi
  if grep -qE 'bad_alloc|Failed to allocate|Cannot allocate memory|out of memory|length_error' "$err"; then echo "blow-up"; return; fi
  if [[ $rc -ge 128 || $rc -eq 3 ]] || grep -q 'internal error' "$err"; then echo "crash"; return; fi
  if [[ $rc -eq 0 ]]; then
    if grep -qiwE 'nan|-nan|inf|-inf|infinity|success' "$out" "$err" ||
       { [[ $# -gt 0 ]] && grep -rIqiwE 'nan|-nan|inf|-inf|infinity' "$@" 2>/dev/null; }; then
      echo "misleading"
    else
      echo "accepted"
    fi
    return
  fi
  if [[ $last == *Success ]]; then echo "misleading"; return; fi
  # A batch exits with its count of failed sequences, the last progress line naming the failure.
  local clean=0
  ! LC_ALL=C grep -q $'[\x01-\x08\x0b-\x1f\x7f]' "$err" && iconv -f UTF-8 -t UTF-8 "$err" >/dev/null 2>&1 && clean=1
  if [[ $clean -eq 1 && ${#last} -le 1400 ]] &&
     { [[ ($rc -eq 1 || $rc -eq 2) && $last == "hypotrack: error: "* ]] ||
       [[ $rc -ge 1 && $rc -le 100 && $CASE_CMD == batch && $last == "batch: "*" FAILED: "* ]]; }; then
    echo "refused"
  else
    echo "unclean"
  fi
}

# Each case's address-space cap (KiB). The cases that run MoveNet raise it to NODE_VMEM: Node's
# WebAssembly reserves about 12 GiB of address space (not memory) and fails to start below it.
VMEM=6000000
NODE_VMEM=16000000
# t [-o OUTPUT]... [-e VAR=VALUE]... -- ARGS: run hypotrack ARGS as one case. "@O" in an argument
# becomes a fresh path under $W/o (an output of the case, checked for nan/inf when accepted).
t() {
  local outs=() envs=() a
  while [[ $1 != -- ]]; do
    case $1 in -o) outs+=("$2") ;; -e) envs+=("$2") ;; esac
    shift 2
  done
  shift
  n=$((n + 1))
  local o=$W/o/$n args=()
  for a in "$@"; do args+=("${a//@O/$o}"); done
  [[ "$*" == *@O* ]] && outs+=("$o"*)
  CASE_CMD=${args[0]}
  local before after loss="" rc
  before=$(snapshot)
  local as=(); [[ -n ${AS_NOBODY:-} ]] && as=(setpriv --reuid=65534 --regid=65534 --clear-groups)
  (ulimit -v "$VMEM"; exec env "${envs[@]}" "${as[@]}" "$TIMEOUT" -k 5 60 "$H" "${args[@]}") >"$W/stdout" 2>"$W/stderr" </dev/null
  rc=$?
  after=$(snapshot)
  [[ $before != "$after" ]] && loss=$(diff <(echo "$before") <(echo "$after") | grep '^[<>]' | head -3 | tr '\n' ' ')
  [[ "$*" == *@O* ]] && outs=("$o"*)
  local class; class=$(classify "$rc" "$W/stderr" "$W/stdout" "$loss" "${outs[@]}")
  local last; last=$(tail -n 1 "$W/stderr" | one_line)
  [[ -n $loss ]] && last="changed: $(echo "$loss" | one_line)"
  record_case "$n" "$(shown "${envs[@]}" hypotrack "${args[@]}" | one_line)" "$rc" "$class" "$last"
  if [[ $class != accepted && $class != refused ]]; then
    say "case $n: $class: $(shown hypotrack "${args[@]}" | cut -c1-200)"
    say "    $last"
  fi
  # Restore a protected file a case damaged, so later cases start from the base.
  [[ -n $loss ]] && restore_base
  return 0
}
restore_base() {
  cp "$root/data/mocap/cmu_131_01_start_walk_stop.bvh" "$P/in.bvh" 2>/dev/null
  mkdir -p "$P/foreign" && echo "not hypotrack's" >"$P/foreign/keep.txt"
}

# with OPTION VALUE ARGS...: one case, ARGS with OPTION's value (if any) replaced by VALUE.
with() {
  local opt=$1 val=$2 skip=0 a args=(); shift 2
  for a in "$@"; do
    if [[ $skip -eq 1 ]]; then skip=0; continue; fi
    [[ $a == "$opt" ]] && { skip=1; continue; }
    args+=("$a")
  done
  t -- "${args[@]}" "$opt" "$val"
}
# paths OPTION VALUE ARGS...: with OPTION VALUE ARGS for every path of BADPATHS (and the
# unreadable file) in place of @P in VALUE; with OPTION and VALUE "", @P in ARGS. few: FEWPATHS.
paths() {
  local opt=$1 val=$2 p list=("${BADPATHS[@]}" ${unreadable:+"$unreadable"}); shift 2
  [[ $opt == few ]] && { list=("${FEWPATHS[@]}"); opt=$val; val=$1; shift; }
  for p in "${list[@]}"; do
    [[ $p == "$unreadable" ]] && AS_NOBODY=1
    if [[ -n $opt ]]; then
      with "$opt" "${val//@P/$p}" "$@"
    else
      local a args=(); for a in "$@"; do args+=("${a//@P/$p}"); done
      t -- "${args[@]}"
    fi
    AS_NOBODY=
  done
}

INTS=(-1 2147483648 99999999999999999999 1000000000)
FLOATS=(nan 1e308 -1 1e999)
TEXTNUMS=(nan -1 1e308 2147483648)
# nums KIND OPTION ARGS...: OPTION with every hostile value of KIND (int, float, text) after ARGS.
nums() {
  local kind=$1 opt=$2 v vals; shift 2
  case $kind in int) vals=("${INTS[@]}") ;; float) vals=("${FLOATS[@]}") ;; *) vals=("${TEXTNUMS[@]}") ;; esac
  for v in "${vals[@]}"; do with "$opt" "$v" "$@"; done
}
SIZES=(0x0 -16x16 99999x99999 16384x16384 16x16x16 2147483648x16)
RANGES=("1:0" "0:0:0" "-5:" "999999999999:" "0:10:-1" "0:2147483648" "%s%n")

# --- the cases ---------------------------------------------------------------------------------
say "running the cases"
m=$W/m   # malformed files; the manifests' relative paths resolve beside them
mkdir -p "$m" && cp -r "$S" "$m/synth"
# man TEXT: batch over a manifest of TEXT, beside $m/synth.
man() { printf '%s\n' "$1" >"$m/man.yaml"; t -- batch "$m/man.yaml" --out @O; }
SEQ='{name: w, videos: [synth/cam1.mp4, synth/cam2.mp4], calib: synth/calib.yaml, init: "synth/truth.bvh:2", frames: "2:4"}'
DEF='defaults: {optimizer: pso, optimizer-options: {particles: 4, generations: 1}, backend: embree, work-size: 40x30, empty-frames: 2, fit-shape: false, overlays: false, keypoints: none}'
if want paths; then
# Input paths, for every command that reads a file.
paths "" "" bvh info @P
paths few "" "" bvh joints @P --frame 0
paths few "" "" bvh convert @P @O.bvh
paths "" "" body @P
paths few "" "" body "$B/walk.bvh" --mapping @P
paths "" "" calib info @P
paths few "" "" calib import @P @O.yaml
paths "" "" prior learn @P --out @O.yaml
paths few "" "" render --bvh @P --width 32 --height 32 --out @O
paths few "" "" render --bvh "$B/walk.bvh" --width 32 --height 32 --image @P --out @O
paths few "" "" render --bvh "$B/walk.bvh" --calib @P --out @O
paths few "" "" profile --bvh @P --dof Hips.Yrotation --steps 3 --width 80 --height 60
paths few "" "" profile --bvh "$B/walk.bvh" --dof Hips.Yrotation --steps 3 --width 80 --height 60 --config @P
paths few "" "" synth --bvh @P --frames 0:2 --cameras 1 --size 32x32 --out @O
paths few "" "" synth --bvh "$B/walk.bvh" --frames 600:602 --cameras 1 --size 32x32 --background @P --out @O
paths few "" "" synth --bvh "$B/walk.bvh" --frames 600:602 --calib @P --size 32x32 --out @O
paths few "" "" verify --bvh @P --batch 2 --width 32 --height 32
paths "" "" bench --replot @P --plot @O.png
paths few "" "" bench --width 32 --height 32 --batch 4 --views 1 --backend embree --repeat 1 --naive-hypotheses 32 --bvh @P
paths "" "" observe --video @P --frames 0:3 --init-frames 2 --out @O
paths few "" "" observe --video "$S/cam1.mp4" --calib @P --frames 0:3 --init-frames 2 --out @O
paths few "" "" observe --video "$S/cam1.mp4" --calib "$S/calib.yaml" --frames 0:3 --init-frames 2 --masks @P --out @O
paths few "" "" observe --video "$S/cam1.mp4" --calib "$S/calib.yaml" --frames 0:3 --init-frames 2 --appearance @P --out @O
paths "" "" track --video @P "$S/cam2.mp4" "${TRACK[@]:4}" --out @O
paths few --calib @P "${TRACK[@]}" --out @O
paths few --init-bvh @P:2 "${TRACK[@]}" --out @O
paths few --skeleton @P "${TRACK[@]}" --out @O
paths few --config @P "${TRACK[@]}" --out @O
paths few --body @P "${TRACK[@]}" --out @O
paths few --prior @P "${TRACK[@]}" --out @O
paths few --truth @P "${TRACK[@]}" --out @O
paths few "" "" track --video "${VIDS[@]}" --calib "$S/calib.yaml" --init @P --skeleton "$S/truth.bvh" "${TRACK[@]:8}" --out @O
paths "" "" eval --truth @P --estimate "$B/track" --plot @O.png
paths few "" "" eval --truth "$S" --estimate @P --plot @O.png
paths few "" "" eval --truth "$S" --estimate "$B/track" --camera 1 --calib @P --plot @O.png
paths few "" "" silhouette-iou --track @P --video "${VIDS[@]}" --calib "$S/calib.yaml" --median-frames 3
paths few "" "" silhouette-iou --track "$B/track" --video "${VIDS[@]}" --calib @P --median-frames 3
paths few "" "" silhouette-iou --track "$B/track" --video @P "$S/cam2.mp4" --calib "$S/calib.yaml" --median-frames 3
paths few "" "" silhouette-iou --track "$B/track" --video "${VIDS[@]}" --calib "$S/calib.yaml" --median-frames 3 --body @P
paths "" "" batch @P --out @O
paths "" "" batch report @P
paths few "" "" batch slurm @P --out @O

fi
if want numbers; then
# Numbers: every numeric option, with cheap values for the rest.
for o in --frame; do nums int $o bvh joints "$B/walk.bvh"; nums int $o body "$B/walk.bvh"; done
for o in --start --end --step --precision; do nums int $o bvh convert "$B/walk.bvh" @O.bvh; done
nums float --scale bvh convert "$B/walk.bvh" @O.bvh
for v in w "" 1 %s -y; do t -- bvh convert "$B/walk.bvh" @O.bvh --up "$v"; done
R=(render --bvh "$B/walk.bvh" --width 32 --height 32 --out @O)
for o in --frame --view --width --height; do nums int $o "${R[@]}"; done
PR=(profile --bvh "$B/walk.bvh" --dof Hips.Yrotation --steps 3 --width 80 --height 60 --backend embree)
for o in --frame --steps --width --height; do nums int $o "${PR[@]}"; done
for o in --range --azimuth; do nums float $o "${PR[@]}"; done
nums int --seed "${PR[@]}"
for v in -1 99999999999 1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17 abc ","; do t -- "${PR[@]}" --groups "$v"; done
t -- "${PR[@]}" --dof '%s%n'
t -- "${PR[@]}" --dof Hips.Yrotation --dof2 Hips.Yrotation
SY=(synth --bvh "$B/walk.bvh" --frames 600:602 --cameras 1 --size 32x32 --out @O)
for o in --cameras --jpeg --empty-frames --seed; do nums int $o "${SY[@]}"; done
nums float --noise "${SY[@]}"
for v in "${SIZES[@]}"; do with --size "$v" "${SY[@]}"; done
for v in "${RANGES[@]}"; do with --frames "$v" "${SY[@]}"; done
t -- "${SY[@]}" --shape 'caucasian-female-young=nan'
t -- "${SY[@]}" --shape 'caucasian-female-young=1e308'
t -- "${SY[@]}" --shape '%s%n=1'
VE=(verify --bvh "$B/walk.bvh" --batch 2 --views 1 --width 32 --height 32)
for o in --frame --batch --views --width --height --groups --seed --chunk --memory-budget; do nums int $o "${VE[@]}"; done
nums float --sigma "${VE[@]}"
BE=(bench --width 32 --height 32 --batch 4 --views 1 --backend embree --repeat 1 --naive-hypotheses 32 --bvh "$B/walk.bvh")
for o in --repeat --naive-hypotheses --frame; do nums int $o "${BE[@]}"; done
for o in --width --height --batch --views; do for v in -1 0 2147483648 1000000000; do with $o $v "${BE[@]}"; done; done
BT=(bench --track --track-views 1 --track-size 64x48 --track-frames 2 --track-backend embree --track-optimizer pso
    --track-optimizer-options '{"particles": 2, "generations": 1}' --track-no-fit-shape --track-keypoints none --bvh "$B/walk.bvh")
for v in 0 -1 1000000000 2147483648; do with --track-frames "$v" "${BT[@]}"; with --track-views "$v" "${BT[@]}"; done
for v in "${SIZES[@]}"; do with --track-size "$v" "${BT[@]}"; done
for v in nan 1e308 -1; do t -- "${BT[@]}" --track-scale "$v"; t -- "${BT[@]}" --track-hypotheses "$v"; done
OB=(observe --video "$S/cam1.mp4" --calib "$S/calib.yaml" --frames 0:3 --init-frames 2 --work-size 40x30 --out @O)
for o in --view --init-frames --appearance-start; do nums int $o "${OB[@]}"; done
for o in --learning-rate --threshold; do nums float $o "${OB[@]}"; done
for v in "${SIZES[@]}"; do with --work-size "$v" "${OB[@]}"; done
for v in "${RANGES[@]}"; do with --frames "$v" "${OB[@]}"; done
t -- "${OB[@]}" --appearance "$S/truth.bvh" --appearance-start 2 --groups-plot @O.png
for o in --hypotheses --coarse-work-fraction --scale --foreground-threshold --seed --background-frames --empty-frames \
         --lost-view-foreground --root-pivot --max-error-mm; do nums text $o "${TRACK[@]}" --out @O; done
for v in "${SIZES[@]}"; do with --work-size "$v" "${TRACK[@]}" --out @O; t -- "${TRACK[@]}" --out @O --coarse-work-size "$v"; done
for v in "${RANGES[@]}"; do with --frames "$v" "${TRACK[@]}" --out @O; done
for v in '{"particles": 1e9}' '{"particles": -1}' '[1]' '{"particles": "x"}' '{' '{"particles": 4, "particles": 5}' \
         '{"generations": 1e999}' '{"nosuch": 1}' "$(printf '[%.0s' {1..100000})" "{\"x\": \"$(head -c 100000 /dev/zero | tr '\0' a)\"}"; do
  with --optimizer-options "$v" "${TRACK[@]}" --out @O
done
for v in '%s%n' nosuch ''; do with --optimizer "$v" "${TRACK[@]}" --out @O; with --backend "$v" "${TRACK[@]}" --out @O; done
for v in '%s' 99 0 cam1,cam1 ''; do t -- "${TRACK[@]}" --out @O --cameras "$v"; done
t -- "${TRACK[@]}" --out @O --on-bad-frame '%s%n'
t -- "${TRACK[@]}" --out @O --foreground-at '%n'
for v in 99999999999 -1 '' '%s'; do with --init-bvh "$S/truth.bvh:$v" "${TRACK[@]}" --out @O; done
with --init-bvh "$S/truth.bvh" "${TRACK[@]}" --out @O
with --empty-frames 0 "${TRACK[@]}" --out @O --background "$S/cam1.mp4:0:2" "$S/cam2.mp4:0:2"
with --empty-frames 0 "${TRACK[@]}" --out @O --background "$S/cam1.mp4:0:99999999999" "$S/cam2.mp4:0:2"
with --empty-frames 0 "${TRACK[@]}" --out @O --background /dev/zero "$S/cam2.mp4"
PL=(prior learn "$B/walk.bvh" --out @O.yaml)
for o in --rate --variance; do nums float $o "${PL[@]}"; done
nums int --components "${PL[@]}"
for v in "${RANGES[@]}"; do with --frames "$v" "${PL[@]}"; done
EV=(eval --truth "$S" --estimate "$B/track" --plot @O.png)
for v in -1 0 2147483648 1e9 99999999999; do t -- eval --truth "$S" --oracle "$v" --plot @O.png; done
t -- "${EV[@]}" --camera 99 --calib "$S/calib.yaml"
t -- "${EV[@]}" --camera '%s%n' --calib "$S/calib.yaml"
SI=(silhouette-iou --track "$B/track" --video "${VIDS[@]}" --calib "$S/calib.yaml" --median-frames 3 --work-size 40x30)
for o in --median-frames --mog2-history --open; do nums int $o "${SI[@]}"; done
for o in --median-threshold --mog2-var-threshold --threshold; do nums float $o "${SI[@]}"; done
for v in "${SIZES[@]}"; do with --work-size "$v" "${SI[@]}"; done
t -- "${SI[@]}" --method '%s%n'
t -- "${SI[@]}" --method mog2 --mog2-history 2
t -- "${SI[@]}" --pictures @O
BA=(batch "$B/manifest.yaml" --out @O)
for o in --checkpoint-every --jobs --threads; do nums int $o "${BA[@]}"; done
nums float --checkpoint-seconds "${BA[@]}"
for v in 1/0 5/3 -1/2 0/99999999999 0/2147483648 a/b 0/1/2 %s/%n ""; do t -- "${BA[@]}" --shard "$v"; done
t -e SLURM_ARRAY_TASK_ID=99999999999 -e SLURM_ARRAY_TASK_COUNT=2 -- "${BA[@]}"
t -e SLURM_CPUS_PER_TASK=1000000000 -- "${BA[@]}"
t -e SLURM_CPUS_PER_TASK=-5 -- "${BA[@]}"
t -- "${BA[@]}" --fault '%s%n:1'
t -- "${BA[@]}" --fault 'x:99999999999'
SL=(batch slurm "$B/manifest.yaml" --out @O)
for o in --checkpoint-every --cpus --tasks; do nums int $o "${SL[@]}"; done
nums float --checkpoint-seconds "${SL[@]}"
for v in '%s%n' '00:00:00' '$(touch /tmp/hostile-pwned)' $'a\nb' '-1' '99999999:00:00'; do t -- "${SL[@]}" --time "$v"; done
for v in '$(touch /tmp/hostile-pwned)' '%n' $'x\ny' "'"; do t -- "${SL[@]}" --partition "$v"; done
t -e PATH=/nonexistent -- "${SL[@]}" --submit
t -e SLURM_CONF=/nonexistent -- "${SL[@]}" --submit --wait
t -- "${SL[@]}" --wait
for v in 99999 '%s%n' -1 ''; do t -- info --device "$v"; done
t -- info --calibrate --device 99999

fi
if want yaml; then
# Malformed YAML and JSON, for every reader of them.
yamls() {   # the YAML variants, written to $m/<name>.yaml
  printf 'a: &a [*a]\n' >"$m/alias-self.yaml"
  { echo 'a0: &a0 [x, x, x, x, x, x, x, x, x, x]'
    for i in $(seq 1 24); do j="*a$((i - 1))"; echo "a$i: &a$i [$j, $j, $j, $j, $j, $j, $j, $j, $j, $j]"; done; } >"$m/alias-bomb.yaml"
  printf '%s' "$(printf '[%.0s' {1..5000})" >"$m/deep.yaml"
  printf 'a: 1\na: 2\n' >"$m/dup.yaml"
  printf '[1, 2, 3]\n' >"$m/list.yaml"
  printf 'just text\n' >"$m/scalar.yaml"
  printf '? [a]\n: 1\n' >"$m/complex-key.yaml"
  { printf 'a: "'; head -c 15000000 /dev/zero | tr '\0' x; printf '"\n'; } >"$m/huge-string.yaml"
  printf 'a: !!binary |\n  ////\n' >"$m/tag.yaml"
  printf '%%YAML 1.2\n---\na: 1\n---\nb: 2\n' >"$m/two-docs.yaml"
  printf 'a: [1, 2\n' >"$m/unclosed.yaml"
  printf 'a: \xff\xfe\x01\n' >"$m/bytes.yaml"
}
yamls
YAMLS=("$m"/*.yaml)
for f in "${YAMLS[@]}"; do
  t -- batch "$f" --out @O
  t -- body "$B/walk.bvh" --mapping "$f"
  t -- calib info "$f"
  with --config "$f" "${TRACK[@]}" --out @O
done
for f in "$m/alias-self.yaml" "$m/alias-bomb.yaml" "$m/deep.yaml" "$m/huge-string.yaml"; do
  with --prior "$f" "${TRACK[@]}" --out @O
  t -- profile --bvh "$B/walk.bvh" --dof Hips.Yrotation --steps 3 --width 80 --height 60 --config "$f"
done
# Manifests with wrong types and values.
man "sequences: 5"
man "sequences: []"
man "sequences: [5]"
man "$DEF"$'\n'"sequences: [$SEQ, $SEQ]"
man "$DEF"$'\n'"sequences: [{name: summary.json, videos: [synth/cam1.mp4, synth/cam2.mp4], calib: synth/calib.yaml, init: \"synth/truth.bvh:2\"}]"
man "$DEF"$'\n'"sequences: [{name: ../escape, videos: [synth/cam1.mp4, synth/cam2.mp4], calib: synth/calib.yaml, init: \"synth/truth.bvh:2\"}]"
man "$DEF"$'\n'"sequences: [{name: /abs, videos: [synth/cam1.mp4, synth/cam2.mp4], calib: synth/calib.yaml, init: \"synth/truth.bvh:2\"}]"
man "$DEF"$'\n'"sequences: [{name: '%s%n', videos: [synth/cam1.mp4, synth/cam2.mp4], calib: synth/calib.yaml, init: \"synth/truth.bvh:2\", frames: \"2:4\"}]"
man "$DEF"$'\n'"sequences: [{name: w, videos: [/dev/zero, synth/cam2.mp4], calib: synth/calib.yaml, init: \"synth/truth.bvh:2\"}]"
man "$DEF"$'\n'"sequences: [{name: w, videos: [synth/cam1.mp4, synth/cam2.mp4], calib: synth/calib.yaml, init: \"synth/truth.bvh:2\", frames: \"2:4\", options: {hypotheses: nan}}]"
man "$DEF"$'\n'"sequences: [{name: w, videos: [synth/cam1.mp4, synth/cam2.mp4], calib: synth/calib.yaml, init: \"synth/truth.bvh:2\", frames: \"2:4\", options: {empty-frames: 99999999999}}]"
man "$DEF"$'\n'"sequences: [{name: w, videos: [synth/cam1.mp4, synth/cam2.mp4], calib: synth/calib.yaml, init: \"synth/truth.bvh:2\", frames: \"2:4\", options: {threads: 100000}}]"
man "$DEF"$'\n'"sequences: [{name: w, videos: [synth/cam1.mp4, synth/cam2.mp4], calib: synth/calib.yaml, init: \"synth/truth.bvh:99999999999\"}]"
man "$DEF"$'\n'"sequences: [{name: w, videos: [synth/cam1.mp4, synth/cam2.mp4], calib: synth/calib.yaml, init: \"synth/truth.bvh:2\", frames: \"2:4\", truth: /dev/urandom}]"
man "$DEF"$'\n'"sequences: [{name: w, videos: [synth/cam1.mp4, synth/cam2.mp4], calib: synth/calib.yaml, init: \"synth/truth.bvh:2\", frames: \"2:4\", nosuch: 1}]"
fi
if want json; then
# JSON inputs: a pose, a bench report, a batch summary, a markers and a frames file.
jsons() {
  printf '{"a": ' >"$1/deep.json"; printf '[%.0s' {1..100000} >>"$1/deep.json"
  printf '{"a": 1, "a": 2}\n' >"$1/dup.json"
  printf '[]\n' >"$1/list.json"
  printf '{"a": NaN}\n' >"$1/nan.json"
  printf '{"a": 1e999}\n' >"$1/overflow.json"
  printf '{"a": "\\ud800"}\n' >"$1/surrogate.json"
  printf '{"a": "x' >"$1/cut.json"
  { printf '{"a": "'; head -c 20000000 /dev/zero | tr '\0' x; printf '"}\n'; } >"$1/huge-string.json"
}
mkdir -p "$m/json" && jsons "$m/json"
for f in "$m"/json/*.json "$B/bench.json"; do
  t -- track --video "${VIDS[@]}" --calib "$S/calib.yaml" --init "$f" --skeleton "$S/truth.bvh" "${TRACK[@]:8}" --out @O
  t -- bench --replot "$f" --plot @O.png
done
printf '{"channels": [%s]}\n' "$(seq -s, 1 10)" >"$m/pose-short.json"
printf '{"dofs": {"Hips.Yrotation": 1e308}}\n' >"$m/pose-huge.json"
printf '{"dofs": {"Hips.Yrotation": 540}}\n' >"$m/pose-wrap.json"
for f in "$m"/pose-*.json; do t -- track --video "${VIDS[@]}" --calib "$S/calib.yaml" --init "$f" --skeleton "$S/truth.bvh" "${TRACK[@]:8}" --out @O; done
sed 's/"hypotheses_per_second": *[0-9.e+]*/"hypotheses_per_second": -1/g' "$B/bench.json" >"$m/bench-neg.json"
sed 's/"batch": *[0-9]*/"batch": 99999999999999999999/' "$B/bench.json" >"$m/bench-big.json"
for f in "$m/bench-neg.json" "$m/bench-big.json"; do t -- bench --replot "$f" --plot @O.png; done
for f in "$m"/json/*.json; do
  r=$W/o/report-$(basename "$f" .json) && mkdir -p "$r" && cp "$f" "$r/summary-0-of-1.json"
  t -- batch report "$r" --out @O
done
r=$W/o/report-sparse && mkdir -p "$r" && truncate -s 300M "$r/summary-0-of-1.json" && t -- batch report "$r" --out @O
r=$W/o/report-dev && mkdir -p "$r" && ln -s /dev/zero "$r/summary-0-of-1.json" && t -- batch report "$r" --out @O
r=$W/o/report-fifo && mkdir -p "$r" && mkfifo "$r/summary-0-of-1.json" && t -- batch report "$r" --out @O
r=$W/o/report-dir && mkdir -p "$r/summary-0-of-1.json" && t -- batch report "$r" --out @O
r=$W/o/report-wrong && mkdir -p "$r" && echo '{"sequences": 5}' >"$r/summary-0-of-1.json" && t -- batch report "$r" --out @O
r=$W/o/report-seq && mkdir -p "$r" && echo '{"sequences": [{"name": 5, "status": []}]}' >"$r/summary-0-of-1.json" && t -- batch report "$r" --out @O
t -- batch report "$B/batch" --out "$B/batch/summary-0-of-1.json"
t -- batch report "$B/batch" --out "$P/foreign"
fi
if want records; then
# Per-frame records: markers.jsonl (eval --truth FILE.jsonl) and frames.jsonl (a track folder).
rec() {   # rec NAME COMMAND: a track folder copy whose frames.jsonl COMMAND rewrote ($f), and a markers file the same
  local d=$W/o/rec-$1; cp -r "$B/track" "$d"; local f=$d/frames.jsonl; eval "$2"; cp -a --sparse=always "$f" "$d/markers.jsonl"
  t -- eval --truth "$S" --estimate "$d" --plot @O.png
  t -- eval --truth "$d/markers.jsonl" --estimate "$B/track" --plot @O.png
  t -- silhouette-iou --track "$d" --video "${VIDS[@]}" --calib "$S/calib.yaml" --median-frames 3 --work-size 40x30
}
rec longline '{ head -n 1 "$B/track/frames.jsonl"; head -c 100000000 /dev/zero | tr "\\0" 1; } >"$f"'
rec notjson 'echo "{x" >"$f"'
rec nan 'sed "s/[0-9]\.[0-9]*/NaN/" "$B/track/frames.jsonl" >"$f"'
rec wrongtype "echo '{\"frame\": \"x\", \"markers\": 5}' >\"\$f\""
rec negframe 'sed "s/\"frame\": *[0-9]*/\"frame\": -99999999999/" "$B/track/frames.jsonl" >"$f"'
rec hugeframe 'sed "s/\"frame\": *[0-9]*/\"frame\": 2147483647/" "$B/track/frames.jsonl" >"$f"'
rec empty ': >"$f"'
rec dupframes 'cat "$B/track/frames.jsonl" "$B/track/frames.jsonl" >"$f"'
rec sparse 'truncate -s 300M "$f"'
rec dev 'rm "$f"; ln -s /dev/urandom "$f"'
rec fifo 'rm "$f"; mkfifo "$f"' 
fi
if want checkpoints; then
# Checkpoints and result files of a batch, then resumed.
ck() {   # ck NAME COMMAND: a copy of the base batch whose newest checkpoint COMMAND ($f) rewrote
  local d=$W/o/ck-$1; cp -r "$B/batch" "$d"; rm -f "$d/.batch/walk/result.json" "$d/.batch/walk"/checkpoint-*; rm -rf "$d/walk"
  local f=$d/.batch/walk/checkpoint-000001.json
  eval "$2"
  t -- batch "$B/manifest.yaml" --out "$d"
}
ck garbage 'head -c 5000 /dev/urandom >"$f"'
ck sparse 'truncate -s 300M "$f"'
ck dev 'ln -s /dev/zero "$f"'
ck fifo 'mkfifo "$f"'
ck dir 'mkdir "$f"'
ck longline '{ head -c 100000000 /dev/zero | tr "\\0" 1; echo; echo "#xxh3-128 00000000000000000000000000000000"; } >"$f"'
ck result-garbage 'head -c 5000 /dev/urandom >"$d/.batch/walk/result.json"'
ck result-sparse 'truncate -s 300M "$d/.batch/walk/result.json"'
ck lock-dir 'rm -f "$d/.batch/walk/lock"; mkdir "$d/.batch/walk/lock"'
ck state-file 'rm -rf "$d/.batch/walk"; echo x >"$d/.batch/walk"'

fi
if want videos; then
# Videos: corrupt, truncated, of another size than the calibration, not a video.
cp "$S/cam1.mp4" "$W/o/corrupt.mp4" && sz=$(stat -c %s "$W/o/corrupt.mp4") &&
  head -c 4000 /dev/urandom | dd of="$W/o/corrupt.mp4" bs=1 seek=$((sz / 2)) conv=notrunc status=none
head -c $(($(stat -c %s "$S/cam1.mp4") / 2)) "$S/cam1.mp4" >"$W/o/half.mp4"
head -c 20000 /dev/urandom >"$W/o/random.mp4"
cp "$B/walk.bvh" "$W/o/text.mp4"
for v in corrupt half random text; do
  t -- track --video "$W/o/$v.mp4" "$S/cam2.mp4" "${TRACK[@]:4}" --out @O
  t -- track --video "$W/o/$v.mp4" "$S/cam2.mp4" "${TRACK[@]:4}" --on-bad-frame predict --out @O
  t -- observe --video "$W/o/$v.mp4" --frames 0:3 --init-frames 2 --out @O
  t -- silhouette-iou --track "$B/track" --video "$W/o/$v.mp4" "$S/cam2.mp4" --calib "$S/calib.yaml" --median-frames 3
done
t -- track --video "$root/data/batch/walk_0/cam1.mp4" "$S/cam2.mp4" "${TRACK[@]:4}" --out @O
t -- track --video "$S/cam1.mp4" "${TRACK[@]:4}" --out @O
t -- track --video "$S/cam1.mp4" "$S/cam2.mp4" "$S/cam2.mp4" "${TRACK[@]:5}" --out @O
t -- synth --bvh "$B/walk.bvh" --frames 600:602 --calib "$B/calib.yaml" --size 32x32 --out @O
with --empty-frames 1000000 "${TRACK[@]}" --out @O
t -- "${TRACK[@]}" --background-frames 1000000 --out @O
with --work-size 16384x16384 "${TRACK[@]}" --out @O

fi
if want outputs; then
# Outputs: existing, foreign, files, read-only, full, inputs (also through links), with '%'.
for cmd in "render --bvh $B/walk.bvh --width 32 --height 32" "synth --bvh $B/walk.bvh --frames 600:602 --cameras 1 --size 32x32" \
           "observe --video $S/cam1.mp4 --frames 0:3 --init-frames 2" "${TRACK[*]}" \
           "silhouette-iou --track $B/track --video ${VIDS[*]} --calib $S/calib.yaml --median-frames 3 --pictures" \
           "batch $B/manifest.yaml"; do
  read -r -a c <<<"$cmd"
  o=--out; [[ ${c[0]} == silhouette-iou ]] && o=""
  for target in "$P/foreign" "$P/file.txt" "$B/synth" "$B/track" "$P" "$W/o/%s%n" "/dev/null" "$W/o/new/deeper/still"; do
    t -- "${c[@]}" $o "$target"
    # --force may replace an earlier output of the same command: not for the base's own.
    [[ ${c[0]} != batch && $target != "$B/${c[0]}" ]] && t -- "${c[@]}" $o "$target" --force
  done
  if [[ $mounted -eq 1 ]]; then
    t -- "${c[@]}" $o "$W/ro/out"
    t -- "${c[@]}" $o "$W/small/out"
  fi
done
for out in "$P/in.bvh" "$P/in-link.bvh" "$P/in-hard.bvh" "$P/foreign" "$W/ro/x.bvh" "$W/small/x.bvh" "/dev/full"; do
  t -- bvh convert "$P/in.bvh" "$out"
  t -- prior learn "$P/in.bvh" --out "$out"
  t -- profile --bvh "$P/in.bvh" --dof Hips.Yrotation --steps 3 --width 80 --height 60 --plot "$out"
  t -- bench --replot "$P/bench.json" --plot "$out"
  t -- eval --truth "$P/in.bvh" --estimate "$B/track" --plot "$out"
done
t -- bench --replot "$P/bench.json" --plot "$P/bench.json"
with --bvh "$P/in.bvh" "${BE[@]}" --out "$P/bench.json" --plot "$P/in-link.bvh"
t -- calib import "$P/in.qca.txt" "$P/in.qca.txt"
cp "$P/file.txt" "$W/o/existing.yaml" && t -- calib import "$P/in.qca.txt" "$W/o/existing.yaml"   # replaced, as named
t -- calib import "$P/in.qca.txt" @O.yaml --videos "$h/%s%n"
t -- calib import "$P/in.qca.txt" @O.yaml --videos /dev/zero
t -- observe --video "$P/cam1.mp4" --frames 0:3 --init-frames 2 --appearance "$S/truth.bvh" --calib "$S/calib.yaml" --groups-plot "$P/cam1.mp4" --out @O
t -- render --bvh "$B/walk.bvh" --width 32 --height 32 --image "$P/cam1.mp4" --out "$P"
t -- batch slurm "$B/manifest.yaml" --out "$P/foreign"
t -- batch slurm "$B/manifest.yaml" --out "$B"
[[ $mounted -eq 1 ]] && t -- batch slurm "$B/manifest.yaml" --out "$W/ro/b" && t -- batch report "$B/batch" --out "$W/ro/r"

fi
if want interrupts; then
# Interrupted runs (SIGINT, SIGTERM, SIGKILL mid-run, then the same command again) and two runs
# on one output at once. Each pair is one case: its status the rerun's, a leftover temporary
# folder or a refusing rerun counting against it.
LONG=(track --video "${VIDS[@]}" --calib "$S/calib.yaml" --init-bvh "$S/truth.bvh:2" --frames 2: --empty-frames 2
      --optimizer pso --optimizer-options '{"particles": 64, "generations": 8}' --work-size 80x60 --backend embree
      --keypoints none)
interrupt() {   # interrupt SIGNAL DELAY ARGS...: ARGS ("@O" as in t) killed by SIGNAL after DELAY s, then rerun
  local sig=$1 delay=$2; shift 2
  local o=$W/o/int-$sig-$n a args=()
  for a in "$@"; do args+=("${a//@O/$o}"); done
  (ulimit -v 6000000; exec timeout -k 5 60 "$H" "${args[@]}") >/dev/null 2>"$W/int.err" </dev/null &
  local pid=$!
  # The signal goes to hypotrack itself: timeout passes SIGINT and SIGTERM on, but a SIGKILLed
  # timeout would leave its child running.
  sleep "$delay"
  local child; child=$(pgrep -P "$pid" | head -n 1)
  [[ -n $child ]] && kill -s "$sig" "$child" 2>/dev/null
  wait "$pid"
  local rc=$?
  # What must not stay after a caught signal: a temporary folder or file beside the output.
  if [[ $sig != KILL ]] && ls -a "$(dirname "$o")" | grep -q "^\.$(basename "$o").*tmp"; then
    n=$((n + 1)); record_case "$n" "$(shown kill -"$sig" hypotrack "${args[@]}" | one_line)" "$rc" "data-loss" \
      "a temporary folder stayed after $sig"; say "case $n: a temporary stayed after $sig"
  elif [[ $rc -eq 3 ]] || grep -q 'internal error' "$W/int.err"; then
    n=$((n + 1)); record_case "$n" "$(shown kill -"$sig" hypotrack "${args[@]}" | one_line)" "$rc" "crash" \
      "$(tail -n 1 "$W/int.err" | one_line)"; say "case $n: crash on $sig"
  fi
  # The rerun: --force only where the first run finished (an earlier output of the same command).
  local again=("$@"); [[ -e $o && ${args[0]} != batch ]] && again+=(--force)
  for a in "${!again[@]}"; do again[$a]=${again[$a]//@O/$o}; done
  t -- "${again[@]}"
  [[ ${args[0]} == batch ]] && { [[ -s $o/summary.json ]] || say "batch rerun left no summary in $o"; }
}
for sig in INT TERM KILL; do
  interrupt $sig 3 "${LONG[@]}" --out @O
  interrupt $sig 2 synth --bvh "$B/walk.bvh" --frames 600:700 --cameras 2 --size 160x120 --out @O
  interrupt $sig 2 observe --video "$S/cam1.mp4" --frames 0:8 --init-frames 2 --out @O
  interrupt $sig 3 batch "$B/manifest.yaml" --out @O --checkpoint-every 1 --checkpoint-seconds 0
done
concurrent() {   # two runs of ARGS on one output at once, then each checked
  local o=$W/o/conc-$n a args=()
  for a in "$@"; do args+=("${a//@O/$o}"); done
  (ulimit -v 6000000; exec timeout -k 5 60 "$H" "${args[@]}") >/dev/null 2>"$W/conc.err" </dev/null &
  local pid=$!
  t -- "${args[@]}"
  wait "$pid"
  local rc=$?
  n=$((n + 1))
  local class=refused; [[ $rc -eq 0 ]] && class=accepted
  [[ $rc -ge 128 || $rc -eq 3 ]] && class=crash
  record_case "$n" "$(shown "(concurrent)" hypotrack "${args[@]}" | one_line)" "$rc" "$class" \
    "$(tail -n 1 "$W/conc.err" | one_line)"
  # Whoever won, the output must be whole: one frames.jsonl line per frame, no temporary folder.
  if [[ ${args[0]} == batch ]]; then
    t -- "${args[@]}"   # a rerun finds it done (or finishes it)
    lines=$(wc -l <"$o/walk/frames.jsonl" 2>/dev/null)
    [[ $lines == 4 ]] || { n=$((n + 1)); record_case "$n" "(check) $o/walk/frames.jsonl" "-" "data-loss" \
      "frames.jsonl has ${lines:-no} lines, not 4"; say "concurrent batch: frames.jsonl ${lines:-missing}"; }
  fi
  # The temporaries (named ".out.tmp...") of either run must be gone.
  if ls -a "$(dirname "$o")" | grep -q "^\.$(basename "$o")\..*tmp"; then
    n=$((n + 1)); record_case "$n" "(check) $(basename "$o")" "-" "data-loss" "a temporary stayed"
  fi
}
concurrent batch "$B/manifest.yaml" --out @O
concurrent batch "$B/manifest.yaml" --out @O --shard 0/2
concurrent "${TRACK[@]}" --out @O
concurrent synth --bvh "$B/walk.bvh" --frames 600:604 --cameras 1 --size 32x32 --out @O

fi
if want keypoints; then
# The keypoints command. MoveNet runs in Node at about 0.3 s a view-frame: the refusals come
# before it starts, and only four runs detect, 2 frames each.
KP=(keypoints --video "${VIDS[@]}" --frames 0:2 --out @O)
paths "" "" keypoints --video @P --frames 0:2 --out @O
paths few "" "" keypoints --video "$S/cam1.mp4" @P --frames 0:2 --out @O
paths few --calib @P "${KP[@]}"
VMEM=$NODE_VMEM
t -- "${KP[@]}" --calib "$S/calib.yaml" --model lightning --overlay
t -- keypoints --video "$S/cam1.mp4" --frames 0:2 --out @O --overlay --json
with --out "$W/o/%s%n-kp" "${KP[@]}"
[[ $mounted -eq 1 ]] && with --out "$W/small/kp" "${KP[@]}"
VMEM=6000000
t -- "${KP[@]}"   # under the usual cap: Node's WebAssembly cannot start, and the message says why
with --calib "$B/calib.yaml" "${KP[@]}"
for v in "${RANGES[@]}"; do with --frames "$v" "${KP[@]}"; done
for v in '%s%n' nosuch '' THUNDER $'thunder\n'; do with --model "$v" "${KP[@]}"; done
for target in "$P/foreign" "$P/file.txt" "$B/synth" "$B/keypoints" "$P" /dev/null; do
  with --out "$target" "${KP[@]}"
done
[[ $mounted -eq 1 ]] && with --out "$W/ro/kp" "${KP[@]}"
t -- keypoints --video "$S/cam1.mp4" "$S/cam1.mp4" "$S/cam1.mp4" --calib "$S/calib.yaml" --frames 0:2 --out @O

fi
# Hostile keypoint folders (copies of the base's, one file or folder changed), for track
# --keypoints and reproject --keypoints.
KPDIRS=()
if want reproject || want keypoint-folders; then
kp() {   # kp NAME COMMAND: $d a copy of the base keypoints that COMMAND changed ($f: cam1's frame 3)
  local d=$m/kp-$1; rm -rf "$d"; cp -r "$B/keypoints" "$d"; local f=$d/cam1/000003_keypoints.json
  eval "$2"
  KPDIRS+=("$d")
}
value() { sed "s/\"pose_keypoints_2d\":\[[^,]*/\"pose_keypoints_2d\":[$1/" "$B/keypoints/cam1/000003_keypoints.json" >"$2"; }
kp notjson 'echo "{x" >"$f"'
kp cut 'head -c 100 "$B/keypoints/cam1/000003_keypoints.json" >"$f"'
kp empty-file ': >"$f"'
kp no-people 'echo "{}" >"$f"'
kp people-not-list 'echo "{\"people\": 5}" >"$f"'
kp three-values 'echo "{\"people\": [{\"pose_keypoints_2d\": [1, 2, 3]}]}" >"$f"'
kp strings 'echo "{\"people\": [{\"pose_keypoints_2d\": [$(printf "\"x\",%.0s" {1..50})\"x\"]}]}" >"$f"'
kp two-layouts 'echo "{\"people\": [{\"pose_keypoints_2d\": [$(seq -s, 1 51)]}, {\"pose_keypoints_2d\": [$(seq -s, 1 75)]}]}" >"$f"'
kp layout-change 'echo "{\"people\": [{\"pose_keypoints_2d\": [$(seq -s, 1 75)]}]}" >"$f"'
kp many-people 'echo "{\"people\": [$(for i in $(seq 1 3000); do printf "{\"pose_keypoints_2d\": [%s]}," "$(seq -s, 1 51)"; done)
  {\"pose_keypoints_2d\": [$(seq -s, 1 51)]}]}" >"$f"'
kp nan 'value NaN "$f"'
kp huge 'value 1e308 "$f"'
kp overflow 'value 1e999 "$f"'
kp far 'value -1e29 "$f"'
kp deep '{ printf "{\"people\": "; printf "[%.0s" {1..100000}; } >"$f"'
kp huge-string '{ printf "{\"people\": [], \"x\": \""; head -c 5000000 /dev/zero | tr "\\0" x; printf "\"}"; } >"$f"'
kp sparse 'truncate -s 300M "$f"'
kp binary 'cp "$h/binary" "$f"'
kp fifo 'rm "$f"; mkfifo "$f"'
kp device 'rm "$f"; ln -s /dev/urandom "$f"'
kp file-loop 'rm "$f"; ln -s "$d/cam1/loop" "$f"; ln -s "$f" "$d/cam1/loop"'
kp folder-as-file 'rm "$f"; mkdir "$f"'
kp folder-loop 'rm -r "$d/cam2"; ln -s cam2 "$d/cam2"'
kp one-view 'rm -r "$d/cam2"'
kp three-views 'cp -r "$d/cam2" "$d/cam3"'
kp no-views 'rm -r "$d/cam1" "$d/cam2"'
kp views-as-files 'rm -r "$d/cam1" "$d/cam2"; echo x >"$d/cam1"; echo x >"$d/cam2"'
kp missing-frame 'rm "$f"'
kp few-frames 'rm "$d"/cam*/00000[3-5]_keypoints.json'
kp other-frames 'rm "$d"/cam*/00000[0-5]_keypoints.json; for v in 1 2; do cp "$B/keypoints/cam$v/000000_keypoints.json" "$d/cam$v/000100_keypoints.json"; done'
kp frame-again 'cp "$f" "$d/cam1/3_keypoints.json"'
kp no-frame-number 'cp "$f" "$d/cam1/keypoints.json"'
kp frame-huge 'cp "$f" "$d/cam1/99999999999_keypoints.json"'
kp frame-far 'cp "$f" "$d/cam1/000999_keypoints.json"'
kp frame-limit 'cp "$f" "$d/cam1/999999_keypoints.json"'
kp odd-name 'mv "$f" "$d/cam1/$(printf "%%s%%n\x01\xff")_000003_keypoints.json"'
kp unreadable 'chmod 000 "$f"'
fi
if want keypoint-folders; then
# track --keypoints with every hostile folder and path; --keypoint-model; the manifest's keypoints.
TK=("${TRACK0[@]}" --out @O)
t -- "${TK[@]}" --keypoints "$B/keypoints"
for d in "${KPDIRS[@]}"; do
  [[ $d == */kp-unreadable && -n $unreadable ]] && AS_NOBODY=1
  t -- "${TK[@]}" --keypoints "$d"
  AS_NOBODY=
done
paths "" "" "${TK[@]}" --keypoints @P
for v in '' '%s%n' DETECT NONE; do t -- "${TK[@]}" --keypoints "$v"; done
for v in '%s%n' nosuch '' THUNDER; do
  t -- "${TK[@]}" --keypoints detect --keypoint-model "$v"
  t -- "${TK[@]}" --keypoints "$B/keypoints" --keypoint-model "$v"
done
t -- "${TK[@]}" --keypoints none --keypoint-model lightning
VMEM=$NODE_VMEM t -- "${TK[@]}" --keypoints detect --keypoint-model lightning
t -- "${TK[@]}" --keypoints "$B/keypoints" --frames 2:
t -- "${TK[@]}" --keypoints "$B/keypoints" --cameras cam1
KSEQ='{name: w, videos: [synth/cam1.mp4, synth/cam2.mp4], calib: synth/calib.yaml, init: "synth/truth.bvh:2", frames: "2:4"'
for v in "$m/kp-notjson" "$m/kp-one-view" /dev/zero "'%s%n'" "[a]" "{a: 1}" nosuch; do
  man "$DEF"$'\n'"sequences: [$KSEQ, options: {keypoints: $v}}]"
done
man "$DEF"$'\n'"sequences: [$KSEQ, options: {keypoints: detect, keypoint-model: '%s%n'}}]"

fi
if want reproject; then
# reproject: bad track folders, keypoint folders, calibrations and cameras.
RP=(reproject --track "$B/track" --keypoints "$B/keypoints" --calib "$S/calib.yaml")
t -- "${RP[@]}"
paths "" "" reproject --track @P --keypoints "$B/keypoints" --calib "$S/calib.yaml"
paths few --keypoints @P "${RP[@]}"
paths few --calib @P "${RP[@]}"
with --calib "$B/calib.yaml" "${RP[@]}"
with --calib "$B/calib.qca.txt" "${RP[@]}"
for d in "${KPDIRS[@]}"; do
  [[ $d == */kp-unreadable && -n $unreadable ]] && AS_NOBODY=1
  with --keypoints "$d" "${RP[@]}"
  AS_NOBODY=
done
for v in 0 3 99 -1 2147483648 '%s%n' '' nosuch cam1,cam2; do t -- "${RP[@]}" --camera "$v"; done
t -- "${RP[@]}" --camera 1 --camera 1
t -- "${RP[@]}" --camera 1 --camera cam1
t -- "${RP[@]}" --camera 2 --json
nums float --min-confidence "${RP[@]}"
with --min-confidence 1 "${RP[@]}"
rp() {   # rp NAME COMMAND: a copy of the base track that COMMAND changed ($d), reprojected
  local d=$m/rp-$1; rm -rf "$d"; cp -r "$B/track" "$d"; eval "$2"
  with --track "$d" "${RP[@]}"
}
rp no-motion 'rm "$d/motion.bvh"'
rp no-frames 'rm "$d/frames.jsonl"'
rp no-summary 'rm "$d/summary.json"'
rp motion-garbage 'head -c 5000 /dev/urandom >"$d/motion.bvh"'
rp motion-other 'cp "$B/walk.bvh" "$d/motion.bvh"'
rp motion-short 'head -n -2 "$B/track/motion.bvh" >"$d/motion.bvh"'
rp frames-notjson 'echo "{x" >"$d/frames.jsonl"'
rp frames-nan 'sed "s/[0-9]\.[0-9]*/NaN/" "$B/track/frames.jsonl" >"$d/frames.jsonl"'
rp frames-huge 'sed "s/\"frame\": *[0-9]*/\"frame\": 2147483647/" "$B/track/frames.jsonl" >"$d/frames.jsonl"'
rp summary-notjson 'echo "{x" >"$d/summary.json"'
rp summary-list 'echo "[]" >"$d/summary.json"'
rp summary-sparse 'truncate -s 300M "$d/summary.json"'
rp summary-fifo 'rm "$d/summary.json"; mkfifo "$d/summary.json"'

fi
if want init; then
# init, and track finding its own first pose. The cases that reach MoveNet run under NODE_VMEM;
# the others are refused before Node starts or read the base's keypoints.
J=$B/jumps
IN=(init --video "$J/cam1.mp4" "$J/cam2.mp4" --calib "$J/calib.yaml" --cameras 1,2 --keypoints "$B/jumps-keypoints"
    --backend embree --no-fit-shape --out @O)
paths "" "" init --video @P "$J/cam2.mp4" --calib "$J/calib.yaml" --cameras 1,2 --keypoints "$B/jumps-keypoints" --out @O
paths few "" "" init --video "$J/cam1.mp4" @P --calib "$J/calib.yaml" --cameras 1,2 --keypoints "$B/jumps-keypoints" --out @O
for o in --calib --skeleton --keypoints --config --body --prior; do paths few $o @P "${IN[@]}"; done
t -- "${IN[@]}"
t -- "${IN[@]}" --json
t -- "${IN[@]}" --skeleton "$B/walk.bvh"
t -- "${IN[@]}" --skeleton "$root/data/mocap/cmu_02_01_walk_iclone.bvh"
for v in 1 4 5 19 20 1000000000 2147483648 -1; do with --frame "$v" "${IN[@]}"; done
for v in nan 1e308 -1 1e999 0.3 5 0; do with --height "$v" "${IN[@]}"; done
for o in --hypotheses --scale --seed --lost-keypoint-residual --coarse-work-fraction; do nums text $o "${IN[@]}"; done
for v in "${SIZES[@]}"; do with --work-size "$v" "${IN[@]}"; done
for v in '%s' 99 0 cam1,cam1 '' 1,2,3; do with --cameras "$v" "${IN[@]}"; done
t -- init --video "$J/cam1.mp4" "$J/cam2.mp4" "$J/cam3.mp4" --calib "$J/calib.yaml" --cameras 1,2 --out @O
t -- init --video "$J/cam1.mp4" --calib "$J/calib.yaml" --cameras 1 --keypoints none --out @O
t -- init --video "$J/cam1.mp4" "$J/cam2.mp4" --calib "$J/calib.yaml" --cameras 1,2 --keypoints "$B/keypoints" --out @O
for target in "$P/foreign" "$P/file.txt" "$J" "$B/jumps-keypoints" "$B/track" "$P" "$W/o/%s%n-init" /dev/null \
              "$J/cam1.mp4" "$W/o/new/deeper/init"; do
  with --out "$target" "${IN[@]}"
  [[ $target != "$B/"* && $target != "$J"* ]] && with --out "$target" "${IN[@]}" --force
done
if [[ $mounted -eq 1 ]]; then with --out "$W/ro/init" "${IN[@]}"; with --out "$W/small/init" "${IN[@]}"; fi
VMEM=$NODE_VMEM
with --keypoints detect "${IN[@]}"
with --keypoints detect "${IN[@]}" --keypoint-model lightning --frame 3
# track with no first pose: init runs on the first frame that shows the person.
TI=(track --video "$J/cam1.mp4" "$J/cam2.mp4" --calib "$J/calib.yaml" --cameras 1,2 --frames 0:4
    --optimizer pso --optimizer-options '{"particles": 4, "generations": 1}' --backend embree --no-overlays
    --no-fit-shape --out @O)
t -- "${TI[@]}"
t -- "${TI[@]}" --keypoint-model lightning --skeleton "$B/walk.bvh"
VMEM=6000000
TI+=(--keypoints "$B/jumps-keypoints")
t -- "${TI[@]}"
with --keypoints none "${TI[@]}"
for v in nan -1 1e999; do t -- "${TI[@]}" --height "$v"; done
paths few --skeleton @P "${TI[@]}"
for v in nan -1 1e999 0; do t -- "${TI[@]}" --lost-keypoint-residual "$v"; done
fi
if want trc; then
# TRC marker files (io/trc.hpp) as eval's --estimate and --truth.
TRC=$B/track/markers.trc
[[ -s $TRC ]] || { say "the base track wrote no markers.trc"; exit 1; }
trc() {   # trc NAME COMMAND: $f (a .trc) as COMMAND wrote it, given as --estimate, then as --truth
  local f=$m/trc-$1.trc; rm -f "$f"; eval "$2"
  t -- eval --truth "$B/track" --estimate "$f" --plot @O.png
  t -- eval --truth "$f" --estimate "$B/track" --plot @O.png
}
row() { sed -n 6p "$TRC"; }   # the first data row
header() { head -n "$1" "$TRC"; }
trc valid 'cp "$TRC" "$f"'
trc crlf 'sed "s/\$/\r/" "$TRC" >"$f"'
trc not-trc 'echo hello >"$f"'
trc empty ': >"$f"'
trc header-only 'header 5 >"$f"'
trc three-lines 'header 3 >"$f"'
trc no-numframes 'sed "2s/NumFrames/NumFramez/" "$TRC" >"$f"'
for v in nan 0 -1 1e308 1e999 x; do trc "rate-$v" "sed '3s/^[^\t]*/$v/' \"\$TRC\" >\"\$f\""; done
for v in 2147483647 2147483648 99999999999 -1 x; do trc "numframes-$v" "awk -F'\t' -v OFS='\t' 'NR == 3 { \$3 = \"$v\" } 1' \"\$TRC\" >\"\$f\""; done
for v in 1000000000 0 -1 16; do trc "nummarkers-$v" "awk -F'\t' -v OFS='\t' 'NR == 3 { \$4 = \"$v\" } 1' \"\$TRC\" >\"\$f\""; done
for v in feet '' '%s%n'; do trc "units-$v" "awk -F'\t' -v OFS='\t' 'NR == 3 { \$5 = \"$v\" } 1' \"\$TRC\" >\"\$f\""; done
trc mm 'awk -F"\t" -v OFS="\t" "NR == 3 { \$5 = \"mm\" } 1" "$TRC" >"$f"'
for v in NaN nan inf -inf 1e308 1e999 99999999 0x10 '%s%n'; do
  trc "value-$v" "awk -F'\t' -v OFS='\t' 'NR == 6 { \$3 = \"$v\" } 1' \"\$TRC\" >\"\$f\""
done
trc time-nan 'awk -F"\t" -v OFS="\t" "NR == 6 { \$2 = \"nan\" } 1" "$TRC" >"$f"'
trc frame-huge 'awk -F"\t" -v OFS="\t" "NR == 6 { \$1 = \"2147483648\" } 1" "$TRC" >"$f"'
trc frame-negative 'awk -F"\t" -v OFS="\t" "NR == 6 { \$1 = \"-5\" } 1" "$TRC" >"$f"'
trc frame-max 'awk -F"\t" -v OFS="\t" "NR == 8 { \$1 = \"2147483647\" } 1" "$TRC" >"$f"'
trc frames-repeated '{ header 6; row; tail -n +7 "$TRC"; } >"$f"'
trc too-many-values 'awk -F"\t" -v OFS="\t" "NR == 6 { \$0 = \$0 \"\t1\t2\t3\" } 1" "$TRC" >"$f"'
trc short-rows '{ header 5; tail -n +6 "$TRC" | cut -f1-5; } >"$f"'
trc empty-cells '{ header 5; tail -n +6 "$TRC" | awk -F"\t" -v OFS="\t" "{ \$3 = \"\"; print }"; } >"$f"'
trc names-renamed 'sed "4s/\t[A-Za-z]/\tX/g" "$TRC" >"$f"'
trc names-missing 'sed "4s/\t[^\t]*\t\t\t*\$//" "$TRC" >"$f"'
trc no-rows 'header 5 >"$f"; awk -F"\t" -v OFS="\t" "NR == 3 { \$3 = 0 } 1" "$f" >"$f.x" && mv "$f.x" "$f"'
# Many markers over many short rows: each row must not cost the markers' cells.
trc many-markers '{ printf "PathFileType\t4\t(X/Y/Z)\tx.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n30\t30\t200000\t100000\tm\nFrame#\tTime";
  seq 1 100000 | sed "s/.*/\tm&\t\t/" | tr -d "\n"; printf "\n\tX1\tY1\tZ1\n"; seq 1 200000 | sed "s/\$/\t0/"; } >"$f"'
trc long-line '{ header 5; head -c 100000000 /dev/zero | tr "\\0" 1; echo; } >"$f"'
trc long-name '{ head -n 3 "$TRC"; printf "Frame#\tTime\t"; head -c 20000000 /dev/zero | tr "\\0" x; echo; tail -n +5 "$TRC"; } >"$f"'
trc sparse 'truncate -s 300M "$f"'
trc binary 'cp "$h/binary" "$f"'
trc bytes '{ header 3; printf "Frame#\tTime\t\xff\x01\x1b[2J\n"; tail -n +5 "$TRC"; } >"$f"'
mkfifo "$m/fifo.trc" && t -- eval --truth "$B/track" --estimate "$m/fifo.trc" --plot @O.png
ln -s loop2.trc "$m/loop1.trc" && ln -s loop1.trc "$m/loop2.trc" && t -- eval --truth "$m/loop1.trc" --estimate "$B/track" --plot @O.png
mkdir -p "$m/dir.trc" && t -- eval --truth "$B/track" --estimate "$m/dir.trc" --plot @O.png
ln -s /dev/zero "$m/zero.trc" && t -- eval --truth "$m/zero.trc" --estimate "$B/track" --plot @O.png
t -- eval --truth "$TRC" --estimate "$TRC" --plot @O.png
t -- eval --truth "$root/data/keypoints/pose2sim_static_0-12.trc" --estimate "$B/track" --plot @O.png

fi

# --- the counts --------------------------------------------------------------------------------
echo "hostile run: $n cases ($results)"
# One row a section, in the order run, then all: the cases of each class.
awk -F'\t' 'BEGIN { split("refused accepted crash hang blow-up data-loss misleading unclean", cls, " ")
                    printf "%-17s %6s", "section", "cases"; for (c = 1; c <= 8; ++c) printf " %10s", cls[c]; print "" }
  NR > 1 { if (!($6 in total)) order[++sections] = $6; ++total[$6]; ++count[$6, $4]; ++total["all"]; ++count["all", $4] }
  END { order[++sections] = "all"
        for (i = 1; i <= sections; ++i) { s = order[i]; printf "%-17s %6d", s, total[s]
                                            for (c = 1; c <= 8; ++c) printf " %10d", count[s, cls[c]]; print "" } }' "$results"
[[ -e /tmp/hostile-pwned ]] && { echo "hostile-run: /tmp/hostile-pwned exists: a value reached a shell"; rm -f /tmp/hostile-pwned; }
exit 0
