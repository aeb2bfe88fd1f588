#!/usr/bin/env bash
# One-command check of a machine with a Vulkan GPU (docs/vulkan.md, "GPU check"): builds, prints
# `hypotrack info`, runs the strict `verify` (both kernel paths) at three sizes x 1 and 4 views
# and the `bench` sweep, and writes one JSON (gpu-check.json) plus the bench plot into the
# output folder. About 10 minutes on a GPU; it runs unchanged on lavapipe (slowly: use --short).
#
#   scripts/gpu-check.sh [--out DIR] [--short] [--no-build]
#     --out DIR    output folder (default out/gpu-check), written temp-then-rename
#     --short      tiny sizes and batches (the test runs this on lavapipe)
#     --no-build   use the existing build/ (or $HYPOTRACK, the binary to run)
# Exit status: 0 when every verify meets the strict targets and the bench cross-check agrees.
set -euo pipefail
cd "$(dirname "$0")/.."
out=out/gpu-check
short=0
build=1
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=$2; shift ;;
    --short) short=1 ;;
    --no-build) build=0 ;;
    *) echo "gpu-check: unknown argument '$1' (see the header of $0)" >&2; exit 2 ;;
  esac
  shift
done
bin=${HYPOTRACK:-build/hypotrack}
start=$(date +%s)
if [ "$build" = 1 ]; then
  echo "gpu-check: building" >&2
  bash scripts/build.sh >&2
fi
[ -x "$bin" ] || { echo "gpu-check: no binary at $bin (build first, or set HYPOTRACK)" >&2; exit 1; }

tmp="$out.tmp.$$"
rm -rf "$tmp"
mkdir -p "$tmp"
trap 'rm -rf "$tmp"' EXIT

if [ "$short" = 1 ]; then
  sizes=("64x48" "96x72" "128x96")
  verify_batch=2
  bench_args=(--width 64 --height 48 --batch 8 40 --views 1 4 --repeat 1)
else
  sizes=("160x120" "640x480" "1920x1080")
  verify_batch=32
  bench_args=(--batch 64 256 1024 4096 --views 1 4 --repeat 3)
fi

"$bin" info >&2
"$bin" info --json > "$tmp/info.json"

status=0
verify_files=()
for size in "${sizes[@]}"; do
  for views in 1 4; do
    w=${size%x*}
    h=${size#*x}
    f="$tmp/verify_${size}_v${views}.json"
    echo "gpu-check: verify ${size}, ${views} view(s), batch ${verify_batch}" >&2
    # verify prints its JSON before failing: keep it, note the failure and go on.
    if ! "$bin" verify --batch "$verify_batch" --views "$views" --width "$w" --height "$h" --json > "$f"; then
      status=1
      echo "gpu-check: verify ${size} x ${views} views FAILED" >&2
    fi
    [ -s "$f" ] || echo '{"error": "verify printed nothing"}' > "$f"
    verify_files+=("$f")
  done
done

echo "gpu-check: bench ${bench_args[*]}" >&2
if ! "$bin" bench "${bench_args[@]}" --backend vulkan embree naive --plot "$tmp/bench.png" --json > "$tmp/bench.json"; then
  status=1
  echo "gpu-check: bench FAILED" >&2
fi
[ -s "$tmp/bench.json" ] || echo '{"error": "bench printed nothing"}' > "$tmp/bench.json"

# One JSON: info, every verify, the bench report (each row carries the kernel's shared memory,
# workgroup size and registers against the device's limits), and the wall time.
{
  printf '{"short": %s, "passed": %s, "seconds": %s,\n "info": ' \
    "$([ "$short" = 1 ] && echo true || echo false)" "$([ "$status" = 0 ] && echo true || echo false)" \
    "$(( $(date +%s) - start ))"
  cat "$tmp/info.json"
  printf ',\n "verify": ['
  sep=""
  for f in "${verify_files[@]}"; do printf '%s' "$sep"; cat "$f"; sep=","; done
  printf '],\n "bench": '
  cat "$tmp/bench.json"
  printf '}\n'
} > "$tmp/gpu-check.json"
rm -f "$tmp/info.json" "$tmp/bench.json" "${verify_files[@]}"

rm -rf "$out"
mkdir -p "$(dirname "$out")"
mv "$tmp" "$out"
trap - EXIT
echo "gpu-check: $( [ "$status" = 0 ] && echo passed || echo FAILED ) in $(( $(date +%s) - start )) s; wrote $out/gpu-check.json and $out/bench.png" >&2
exit "$status"
