#!/usr/bin/env bash
# Runs every libFuzzer target for a bounded time, from the committed seeds
# (tests/fuzz/seeds/<target>) and what earlier runs found; crashes go to
# BUILD/fuzz/crashes/. Usage: fuzz.sh BUILD SECONDS_PER_TARGET
# One allocation over 1 GB is a finding (-malloc_limit_mb); the process as
# a whole may grow to 4 GB: OpenCV and Open3D load large dictionaries, and
# FileStorage keeps memory across failed parses.
set -euo pipefail
build=${1:-build-fuzz}
seconds=${2:-60}
here=$(cd "$(dirname "$0")/.." && pwd)
export ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=1
status=0
for b in "$build"/fuzz/fuzz_*; do
  name=$(basename "$b")
  target=${name#fuzz_}
  corpus="$build/fuzz/corpus/$target"
  crashes="$build/fuzz/crashes/$target"
  mkdir -p "$corpus" "$crashes"
  cp -n "$here/tests/fuzz/seeds/$target/"* "$corpus/" 2>/dev/null || true
  echo "== $name, $seconds s"
  if ! "$b" "$corpus" -max_total_time="$seconds" -timeout=10 \
      -rss_limit_mb=4096 -malloc_limit_mb=1024 -max_len=65536 \
      -print_final_stats=1 \
      -artifact_prefix="$crashes/" 2>"$build/fuzz/$target.log"; then
    status=1
    echo "   FOUND a crash: $(ls "$crashes")"
  fi
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" \
    "$build/fuzz/$target.log" | sed 's/^/   /'
done
exit $status
