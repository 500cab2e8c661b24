#!/usr/bin/env bash
# Builds (if needed), seeds and runs one libFuzzer target of tests/fuzz for SECONDS:
#
#   bench/fuzz.sh NAME SECONDS [LIBFUZZER_FLAGS...]
#
# NAME is one of: bvh rig dataset joint_file calib frame_source. The fuzz build lives in
# its own directory (build-fuzz, or $HULLTRACK_FUZZ_BUILD), made with clang
# ($HULLTRACK_FUZZ_CXX, default clang++-14) and -DHULLTRACK_BUILD_FUZZERS=ON. Seeds are
# rewritten on every run from ../shared/data ($HULLTRACK_DATA) and tests/data into
# BUILD/fuzz/seeds/NAME; what the fuzzer finds new is kept in BUILD/fuzz/corpus/NAME
# across runs. A finding (a crash, a sanitizer report, an exception other than
# hulltrack::Error, a hang past -timeout, memory past -rss_limit_mb) leaves its input in
# BUILD/fuzz/artifacts/NAME/ and makes this exit non-zero; a clean run exits 0 and its
# last line is "fuzz NAME: N executions in S s, no finding".
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
names="bvh rig dataset joint_file calib frame_source"

usage() {
  echo "usage: $0 NAME SECONDS [LIBFUZZER_FLAGS...]   (NAME: ${names// /, })" >&2
  exit 1
}
[ $# -ge 2 ] || usage
name=$1
seconds=$2
shift 2
case " $names " in *" $name "*) ;; *) echo "$0: no fuzz target '$name'" >&2; usage ;; esac
case $seconds in '' | *[!0-9]*) echo "$0: SECONDS '$seconds' is not a whole number" >&2; exit 1 ;; esac
[ "$seconds" -gt 0 ] || { echo "$0: SECONDS must be positive" >&2; exit 1; }

build=${HULLTRACK_FUZZ_BUILD:-$root/build-fuzz}
data=${HULLTRACK_DATA:-$root/../shared/data}
[ -d "$data/mocap" ] || { echo "$0: $data holds no mocap/ (set HULLTRACK_DATA)" >&2; exit 1; }
if [ ! -f "$build/build.ninja" ]; then
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_COMPILER="${HULLTRACK_FUZZ_CXX:-clang++-14}" -DHULLTRACK_BUILD_FUZZERS=ON
fi
cmake --build "$build" -j2 --target "fuzz_$name" fuzz_seeds

# Scratch files (the fuzzed inputs, the sandbox) in memory when the machine has /dev/shm.
[ -z "${TMPDIR:-}" ] && [ -d /dev/shm ] && [ -w /dev/shm ] && export TMPDIR=/dev/shm
work="$build/fuzz"
rm -rf "$work/seeds/$name"
"$build/tests/fuzz/fuzz_seeds" "$work/seeds" "$data" "$root/tests/data"
mkdir -p "$work/corpus/$name" "$work/artifacts/$name"

# Inputs past max_len are cut (the real BVH files to their hierarchy and first frames):
# short inputs keep the executions per second up.
case $name in bvh | calib) max_len=8192 ;; *) max_len=4096 ;; esac
supp="$root/tests/sanitizers"
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:${ASAN_OPTIONS:-}"
export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0:${LSAN_OPTIONS:-}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$supp/ubsan.supp:${UBSAN_OPTIONS:-}"
# OpenCV's gPhoto2 video backend probes USB for cameras on every path it is handed and
# leaks libusb's device list (third-party; see tests/sanitizers/lsan.supp); its log lines
# would fill the output.
export OPENCV_VIDEOIO_PRIORITY_GPHOTO2=0 OPENCV_LOG_LEVEL=SILENT
log="$work/$name.log"
status=0
"$build/tests/fuzz/fuzz_$name" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
  -max_len="$max_len" -print_final_stats=1 -artifact_prefix="$work/artifacts/$name/" "$@" \
  "$work/corpus/$name" "$work/seeds/$name" 2>&1 | tee "$log" || status=$?
runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
if [ "$status" -ne 0 ]; then
  echo "fuzz $name: FINDING (exit $status); input in $work/artifacts/$name/" >&2
  exit 1
fi
echo "fuzz $name: ${runs:-?} executions in $seconds s, no finding"
