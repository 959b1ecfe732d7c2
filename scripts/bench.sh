#!/usr/bin/env bash
# Runs every benchmark binary; JSON results go to BUILD/bench/results/.
set -euo pipefail
build=${1:-build}
out="$build/bench/results"
mkdir -p "$out"
for b in "$build"/bench/*_bench; do
  name=$(basename "$b")
  echo "== $name"
  "$b" --benchmark_out="$out/$name.json" --benchmark_out_format=json
done
echo "results in $out"
