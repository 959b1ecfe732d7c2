#!/usr/bin/env bash
# The calibration tutorial on the real top-down rig: chessboard pairs ->
# rig.yaml -> a rectified pair with its epipolar check.
# Usage: scripts/demo.sh [path/to/stereocell] [output folder]
set -euo pipefail
bin=${1:-build/stereocell}
out=${2:-build/demo}
here=$(cd "$(dirname "$0")/.." && pwd)
data=${STEREOCELL_DATA:-$here/../shared/data}
rig_dir="$data/topdown-box-rig"
if [ ! -d "$rig_dir" ]; then
  echo "demo: the real data folder '$rig_dir' is missing (set STEREOCELL_DATA)" >&2
  exit 3
fi
mkdir -p "$out"

echo "== 1. calibrate the top-down rig from 20 chessboard pairs (8x5 inner corners, 15 mm squares)"
"$bin" calibrate --left "$rig_dir/left*.png" --right "$rig_dir/right*.png" \
  --board 8x5 --square-mm 15 -o "$out/rig.yaml" --json "$out/calib.json" \
  --ros "$out/ros"

echo
echo "== 2. rectify one pair and check that its rows line up"
"$bin" rectify "$rig_dir/left01.png" "$rig_dir/right01.png" --rig "$out/rig.yaml" \
  --board 8x5 -o "$out/rectified" --json "$out/rectify.json"

echo
echo "== summary"
/usr/bin/env python3 - "$out/calib.json" "$out/rectify.json" <<'PY' || true
import json, sys
c = json.load(open(sys.argv[1])); r = json.load(open(sys.argv[2]))
rows = [
    ("pairs used", f"{c['pairs_used']} of {c['pairs_total']}", ""),
    ("detector", c["detector"], ""),
    ("stereo RMS", f"{c['rms_px']:.3f} px", "OpenCV careful run: 0.136 px"),
    ("epipolar error", f"{c['epipolar_px']:.3f} px", "OpenCV careful run: 0.062 px"),
    ("baseline", f"{c['baseline_mm']:.2f} +- {c['baseline_std_mm']:.2f} mm", "about 60 mm"),
    ("rectified |dy|", f"{r['vertical_disparity']['mean_abs_px']:.3f} px", "ideal 0"),
]
for name, value, ref in rows:
    print(f"  {name:<16} {value:<22} {ref}")
PY
echo
echo "look at $out/rectified/preview.png: the lines run through the same board corners in both halves"
