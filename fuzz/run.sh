#!/usr/bin/env bash
# Runs fuzz targets for SECONDS each, JOBS at a time, logging to logs/.
#   fuzz/run.sh SECONDS JOBS [TARGET...]      (default: every target)
# Needs the nightly toolchain and cargo-fuzz (cargo install cargo-fuzz).
# A crash stops its target early: its input is in artifacts/<target>/.
set -euo pipefail
cd "$(dirname "$0")"
seconds=${1:?seconds per target}
jobs=${2:?parallel jobs}
shift 2
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
    targets=(model samples_bin samples_csv scene_json obj ply mitsuba image nist)
fi
mkdir -p logs
cargo +nightly fuzz build -O
run() {
    local t=$1 len=16384
    case $t in image | model | samples_bin) len=131072 ;; esac
    cargo +nightly fuzz run -O "$t" -- -max_total_time="$seconds" -max_len=$len \
        -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 > "logs/$t.log" 2>&1 || true
    echo "$t: $(grep -E '^Done|^==[0-9]+== ERROR|panicked' "logs/$t.log" | head -1)"
}
export -f run
export seconds
printf '%s\n' "${targets[@]}" | xargs -P "$jobs" -I{} bash -c 'run {}'
