#!/usr/bin/env bash
# Builds the libFuzzer parser targets (cmake --preset fuzz: clang-14, ASan + UBSan) and runs each
# for a given time or number of executions, one job at a time at nice 19 (the cores are shared).
# Limits: 1 s per input (-timeout), 2 GiB resident (-rss_limit_mb); LeakSanitizer reports leaks.
#
# Usage: scripts/fuzz.sh [-t SECONDS] [-n RUNS] [-T SECONDS] [--save] [TARGET...]
#   -t SECONDS  time per target (default 60)     -n RUNS  stop each target after RUNS executions
#               (run as fresh processes of at most 100,000 executions each on one growing corpus)
#   -T SECONDS  the per-input timeout (default 1; libFuzzer counts wall time, so on a machine
#               whose cores are busy a nice-19 run needs more to report only real hangs).
#               Whatever -T, every input over 1 s of wall time is saved (slow-unit-*) and
#               replayed alone after the run: one that takes over 1 s of CPU alone fails the run.
#   --save      minimise the corpus the run grew into fuzz/corpus/TARGET (then commit it)
#   TARGET      bvh calibration qualisys body_mapping likelihood_config pose_json manifest checkpoint
#               keypoints_json trc (default: all)
# Each target starts from fuzz/corpus/TARGET (copied, so a run never edits the tree unless --save).
# An input that crashes, leaks, times out or runs out of memory is left in
# build-fuzz/artifacts/TARGET/; once fixed, copy it into fuzz/reproducers/TARGET/ so the replay
# ctest (fuzz_replay_TARGET, normal build) keeps checking it. docs/hardening.md has the figures.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=60 runs=-1 timeout=1 save=0 segment=100000 targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    -t) seconds="$2"; shift 2 ;;
    -n) runs="$2"; seconds=0; shift 2 ;;
    -T) timeout="$2"; shift 2 ;;
    --save) save=1; shift ;;
    -h|--help) sed -n '2,20p' "$0"; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done
[ ${#targets[@]} -gt 0 ] || targets=(bvh calibration qualisys body_mapping likelihood_config pose_json manifest checkpoint
                                     keypoints_json trc)

# The fuzz toolchain is not needed by the normal build, so it is installed here, not by setup.sh.
for p in clang-14 libclang-rt-14-dev; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    [ "$(id -u)" -eq 0 ] || { echo "fuzz.sh: need root to install $p" >&2; exit 1; }
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "$p"
  fi
done

nice -n 19 cmake --preset fuzz >/dev/null
# Only the targets asked for: pose_json needs the whole library built with the fuzz flags.
nice -n 19 cmake --build build-fuzz -j "$(nproc)" --target "${targets[@]/%/_fuzz}" >/dev/null

# The checkpoint and pose_json targets write their input to scratch files (temp_directory_path):
# on a RAM-backed /dev/shm those cost microseconds, on the disk milliseconds an input.
[ -d /dev/shm ] && [ -w /dev/shm ] && export TMPDIR=/dev/shm

failed=0
printf '%-13s %10s %8s %7s %8s %10s %s\n' target executions exec/s seconds corpus bytes result
for t in "${targets[@]}"; do
  work=build-fuzz/work/$t artifacts=build-fuzz/artifacts/$t
  rm -rf "$work" && mkdir -p "$work" "$artifacts"
  rm -f "$artifacts"/slow-unit-*
  cp fuzz/corpus/"$t"/* "$work"/
  log=build-fuzz/$t.log
  : >"$log"
  start=$(date +%s.%N)
  rc=0 execs=0 peak=0
  # With -n, the executions run in fresh processes of at most $segment each, on the same growing
  # corpus: ASan's stack depot keeps every distinct allocation stack, and the YAML readers'
  # recursion makes new ones without end, so one long process grows to ~1 GB and slows tenfold.
  left=$runs
  while :; do
    this=$left
    if [ "$runs" -gt 0 ] && [ "$left" -gt "$segment" ]; then this=$segment; fi
    ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
      nice -n 19 build-fuzz/fuzz/${t}_fuzz "$work" -dict=fuzz/dict/$t.dict -timeout="$timeout" -rss_limit_mb=2048 \
        -max_total_time="$seconds" -runs="$this" -max_len=8192 -print_final_stats=1 -report_slow_units=1 \
        -artifact_prefix="$artifacts"/ >>"$log" 2>&1 || rc=$?
    done_now=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
    rss=$(sed -n 's/^stat::peak_rss_mb: *//p' "$log" | tail -1)
    execs=$((execs + ${done_now:-0}))
    [ "${rss:-0}" -gt "$peak" ] && peak=$rss
    [ "$rc" -eq 0 ] && [ "$runs" -gt 0 ] || break
    left=$((runs - execs))
    [ "$left" -gt 0 ] || break
  done
  elapsed=$(echo "$(date +%s.%N) - $start" | bc)
  rate=$(echo "$execs / $elapsed" | bc)
  files=$(find "$work" -type f | wc -l)
  bytes=$(du -sb "$work" | cut -f1)
  result="ok, peak RSS $peak MB"
  if [ "$rc" -ne 0 ]; then result="FAILED (rc $rc, see $log and $artifacts)"; failed=1; fi
  # Slow under load or slow for real: each input that took over 1 s, replayed alone (its CPU
  # time, process start included, so an upper bound).
  slow=0 real=0
  for f in "$artifacts"/slow-unit-*; do
    [ -e "$f" ] || continue
    slow=$((slow + 1))
    /usr/bin/time -o "$work.time" -f '%U %S' build-fuzz/fuzz/${t}_fuzz "$f" >/dev/null 2>&1 || true
    cpu=$(awk '{print $1 + $2}' "$work.time")
    echo "$t: slow input $f: $cpu s of CPU alone" >>"$log"
    if [ "$(echo "$cpu > 1" | bc)" -eq 1 ]; then real=$((real + 1)); fi
  done
  if [ "$slow" -gt 0 ]; then
    result="$result; $slow inputs over 1 s under load, $real over 1 s of CPU alone (see $log)"
    [ "$real" -eq 0 ] || failed=1
  fi
  printf '%-13s %10s %8s %7.0f %8s %10s %s\n' "$t" "${execs:-?}" "${rate:-?}" "$elapsed" "$files" "$bytes" "$result"
  if [ "$save" -eq 1 ] && [ "$rc" -eq 0 ]; then
    # Keep the seeds (real files) and a smallest set of inputs that adds everything the run
    # covered to them: libFuzzer's greedy set cover, which covers the same features as -merge=1
    # with about 30 % fewer files.
    merged=build-fuzz/merged/$t
    rm -rf "$merged" && mkdir -p "$merged"
    cp fuzz/corpus/"$t"/seed_* "$merged"/
    nice -n 19 build-fuzz/fuzz/${t}_fuzz -set_cover_merge=1 "$merged" "$work" -timeout="$timeout" -rss_limit_mb=2048 >>"$log" 2>&1
    rm -rf fuzz/corpus/"$t" && cp -r "$merged" fuzz/corpus/"$t"
  fi
done
exit $failed
