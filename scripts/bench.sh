#!/usr/bin/env bash
# Runs every benchmark binary; JSON results go to BUILD/bench/results/.
set -euo pipefail
build=${1:-build}
out="$build/bench/results"
mkdir -p "$out"
for b in "$build"/bench/*_bench; do
  name=$(basename "$b")
  echo "== $name"
  # Repetitions in random order, so that the load of this shared machine
  # falls on ours and the reference alike; medians are what count.
  "$b" --benchmark_out="$out/$name.json" --benchmark_out_format=json \
    --benchmark_repetitions=3 --benchmark_enable_random_interleaving=true \
    --benchmark_report_aggregates_only=true
  python3 "$(dirname "$0")/bench_ratios.py" "$out/$name.json"
done
# The matchers on MiddEval3 (the acceptance figure), when the data is here.
here=$(cd "$(dirname "$0")/.." && pwd)
data=${STEREOCELL_DATA:-$here/../shared/data}
if [ -d "$data/middlebury/eval3-trainingQ" ]; then
  echo "== stereocell bench (MiddEval3 training, quarter size)"
  "$build/stereocell" bench --data "$data/middlebury/eval3-trainingQ" \
    --matchers sgm,opencv-sgbm3way,opencv-sgbm3way-tuned --threads 2 \
    --json "$out/middlebury_eval3.json" --quiet
else
  echo "== stereocell bench skipped: no $data/middlebury/eval3-trainingQ"
fi
echo "results in $out"
