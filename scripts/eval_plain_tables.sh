#!/usr/bin/env bash
# Rendered plain tables (white, no texture, a lamp's shading and shadows,
# one white object), tilted 10, 15 and 20 degrees towards the cameras,
# seeds 1-6 (3-8 objects): `stereocell objects` with only the rig, then
# `stereocell eval objects`; per stage the plane against the truth, and
# the totals.
#   scripts/eval_plain_tables.sh [build] [out]
set -euo pipefail
build=${1:-build}
out=${2:-$build/eval_plain_tables}
cli="$build/stereocell"
for seed in ${SEEDS:-1 2 3 4 5 6}; do
  for tilt in ${TILTS:-10 15 20}; do
    d="$out/s${seed}t${tilt}"
    mkdir -p "$d"
    "$cli" synth stage -o "$d" --seed "$seed" --texture plain \
      --tilt-deg "$tilt" --white-objects 1 --objects $((3 + seed % 6)) \
      --quiet >/dev/null
    "$cli" objects "$d/left.png" "$d/right.png" --rig "$d/rig.yaml" \
      -o "$d/objects.json" --quiet >/dev/null
    "$cli" eval objects "$d/objects.json" --truth "$d/truth.json" \
      --json "$d/e.json" --quiet >/dev/null
  done
done
python3 - "$out" <<'PY'
import json, math, os, sys
out = sys.argv[1]
truth = found = matched = 0
heights, angles, centres = [], [], []
print("stage     objects found matched  plane: angle deg  centre mm  height mean mm")
for name in sorted(os.listdir(out)):
    d = os.path.join(out, name)
    if not os.path.isfile(os.path.join(d, "e.json")):
        continue
    e = json.load(open(os.path.join(d, "e.json")))
    o = json.load(open(os.path.join(d, "objects.json")))
    t = json.load(open(os.path.join(d, "truth.json")))["table_plane_in_left"]
    rot = o["frames"]["rect_left_from_left"]
    n = [sum(rot[i][k] * t["normal"][k] for k in range(3)) for i in range(3)]
    m, off = o["table"]["normal"], o["table"]["offset_mm"]
    cos = abs(sum(a * b for a, b in zip(n, m))) / math.sqrt(
        sum(a * a for a in n) * sum(b * b for b in m))
    angle = math.degrees(math.acos(min(1.0, cos)))
    centre = -off / m[2] - t["offset_mm"] / n[2]
    h = [abs(r["height_error_mm"]) for r in e["per_object"]
         if "height_error_mm" in r]
    truth += e["truth_objects"]
    found += e["found_objects"]
    matched += e["matched"]
    heights += h
    angles.append(angle)
    centres.append(abs(centre))
    print(f"{name:<9} {e['truth_objects']:>7} {e['found_objects']:>5} "
          f"{e['matched']:>7}  {angle:>16.2f} {centre:>+10.2f} "
          f"{sum(h) / max(len(h), 1):>15.2f}")
within = sum(a <= 0.3 and c <= 1.0 for a, c in zip(angles, centres))
print(f"{len(angles)} stages: {truth} objects, recall {matched / truth:.3f}, "
      f"precision {matched / max(found, 1):.3f}, height error mean "
      f"{sum(heights) / len(heights):.2f} mm; plane within 0.3 degrees and "
      f"1 mm on {within} of {len(angles)}")
PY
