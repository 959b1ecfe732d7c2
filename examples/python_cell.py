#!/usr/bin/env python3
"""stereocell from Python, on the data in ../shared/data:

  1. calibrate a rig from chessboard pairs (OpenCV's sample pairs);
  2. the objects on a real work table (a rectified pair and its rig);
  3. the coloured point cloud of that table, cleaned, into the table frame;
  4. the whole chain into a folder (run.json and every artifact).

  PYTHONPATH=build/python /usr/bin/python3 examples/python_cell.py \
      [--data ../shared/data] [--out out/python] [--show]

--show opens the objects in a cv2 window and the cloud in Open3D's viewer
(when python3-open3d is installed); without it the pictures are written
into --out.
"""
import argparse
import glob
import os

import cv2
import numpy as np

import stereocell as sc


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--data", default=os.path.join(here, "..", "..", "shared",
                                                   "data"))
    ap.add_argument("--out", default="out/python")
    ap.add_argument("--scene", default="cup_upright")
    ap.add_argument("--show", action="store_true")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)

    # 1. Calibration: inner corners 9x6, 25 mm squares (the square size of
    # OpenCV's sample board is not known; 25 gives millimetres at that
    # scale).
    boards = os.path.join(args.data, "opencv-stereo-calib")
    rig, report = sc.calibrate(sorted(glob.glob(boards + "/left*.jpg")),
                               sorted(glob.glob(boards + "/right*.jpg")),
                               board=(9, 6), square_mm=25.0)
    print(f"calibrated {rig}: stereo RMS {report['rms_px']:.3f} px")
    rig.save(os.path.join(args.out, "rig.yaml"))

    # 2. The objects on a real table: the pair is rectified already.
    cell = os.path.join(args.data, "real-tables", "lattermann-dev")
    rig = sc.Rig.load(os.path.join(cell, "calib.txt"))
    scene = os.path.join(cell, args.scene, args.scene)
    left = cv2.imread(scene + "_left_img.png")
    right = cv2.imread(scene + "_right_img.png")
    found = sc.objects(left, right, rig, rectified=True)
    table = found["table"]
    print(f"table {table['distance_mm']:.1f} +- "
          f"{table['distance_sd_mm']:.1f} mm away, tilted "
          f"{table['tilt_deg']:.1f} deg")
    overlay = left.copy()
    for i, o in enumerate(found["objects"]):
        print(f"  object {i}: {o['class']}, {o['height_mm']:.1f} mm tall")
        outline = np.array(o["left"]["vertices_px"], np.int32)
        if len(outline):
            cv2.polylines(overlay, [outline], True, (0, 0, 255), 3)
        cx, cy = map(int, o["left"]["centre_px"])
        cv2.putText(overlay, f"{o['class']} {o['height_mm']:.0f} mm",
                    (cx, cy), cv2.FONT_HERSHEY_SIMPLEX, 1.0, (0, 0, 255), 2)

    # 3. The cloud: disparity over the table's range, metric points in the
    # left rectified frame, then cleaned into the table frame (z up).
    disparity = sc.disparity(left, right, num_disparities=160,
                             min_disparity=64)
    points, colours = sc.cloud(disparity, left, rig, max_depth_mm=1500)
    points, colours, cleaned = sc.clean(points, colours, voxel_mm=2.0,
                                        outlier_neighbours=20)
    print(f"cloud: {len(points)} points in the {cleaned['frame']} frame")

    # 4. The whole chain, its files in a folder.
    run = sc.run(left, right, rig, os.path.join(args.out, "run"),
                 rectified=True)
    for s in run["stages"]:
        print(f"  {s['stage']:<10} {s['status']:<8} {s['ms']:7.1f} ms")

    if args.show:
        cv2.imshow("objects", cv2.resize(overlay, None, fx=0.5, fy=0.5))
        cv2.waitKey(0)
        try:
            import open3d as o3d
            pc = o3d.geometry.PointCloud(
                o3d.utility.Vector3dVector(points.astype(np.float64)))
            pc.colors = o3d.utility.Vector3dVector(colours / 255.0)
            o3d.visualization.draw_geometries([pc])
        except ImportError:
            print("python3-open3d is not installed: no cloud viewer")
    else:
        path = os.path.join(args.out, "objects.png")
        cv2.imwrite(path, overlay)
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
