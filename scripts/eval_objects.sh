#!/usr/bin/env bash
# The objects acceptance run: 10 rendered stages (seeds 1-10, 4-8 objects,
# table 650 mm away) in both textures, `stereocell objects` with the stage
# distance given, `stereocell eval objects`, totals per texture.
#   scripts/eval_objects.sh [build] [out]
set -euo pipefail
build=${1:-build}
out=${2:-$build/eval_objects}
cli="$build/stereocell"
for tex in ${TEXTURES:-low high}; do
  for seed in 1 2 3 4 5 6 7 8 9 10; do
    d="$out/$tex$seed"
    mkdir -p "$d"
    "$cli" synth stage -o "$d" --seed "$seed" --texture "$tex" \
      --objects $((3 + seed % 6)) --quiet >/dev/null
    "$cli" objects "$d/left.png" "$d/right.png" --rig "$d/rig.yaml" \
      -o "$d/objects.json" --stage-distance-mm 650 --quiet >/dev/null
    "$cli" eval objects "$d/objects.json" --truth "$d/truth.json" \
      --json "$d/e.json" --quiet >/dev/null
  done
done
python3 - "$out" "${TEXTURES:-low high}" <<'PY'
import json, sys
out = sys.argv[1]
for tex in sys.argv[2].split():
    truth = found = matched = right = 0
    heights, centres = [], []
    for seed in range(1, 11):
        e = json.load(open(f"{out}/{tex}{seed}/e.json"))
        truth += e["truth_objects"]
        found += e["found_objects"]
        matched += e["matched"]
        right += round(e["class_accuracy"] * e["matched"])
        for r in e["per_object"]:
            if "height_error_mm" in r:
                heights.append(abs(r["height_error_mm"]))
                centres.append(r["centre_error_mm"])
    print(f"{tex:>4} texture: {truth} objects, recall {matched / truth:.3f}, "
          f"precision {matched / max(found, 1):.3f}, class accuracy "
          f"{right / max(matched, 1):.3f}, height error mean "
          f"{sum(heights) / len(heights):.2f} / max {max(heights):.2f} mm, "
          f"centre error mean {sum(centres) / len(centres):.2f} mm")
PY
