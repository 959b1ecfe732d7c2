"""The Python module against the CLI on the same input (bit for bit),
against independent readers (cv2, numpy), and its behaviour on bad input.

Run by `make test` with Debian's /usr/bin/python3 and pytest; needs
PYTHONPATH=build/python, STEREOCELL_CLI (the built CLI) and
STEREOCELL_SOURCE_DIR (for ../shared/data; tests that need it are skipped
without it).
"""
import json
import os
import subprocess
import threading
import time

import cv2
import numpy as np
import pytest

import stereocell as sc

CLI = os.environ.get("STEREOCELL_CLI", "stereocell")
SOURCE = os.environ.get("STEREOCELL_SOURCE_DIR", os.getcwd())
DATA = os.path.join(os.path.dirname(SOURCE), "shared", "data")
REAL = os.path.join(DATA, "real-tables", "lattermann-dev")
CALIB = os.path.join(DATA, "opencv-stereo-calib")
CONES = os.path.join(DATA, "middlebury", "2003-quartersize", "Cones")


def need(path):
    if not os.path.exists(path):
        pytest.skip(f"{path} not found (../shared/data)")


def cli(*args):
    subprocess.run([CLI, *args, "--quiet"], check=True)


def read_pfm(path):
    """An independent PFM reader: header, scale (< 0: little endian), rows
    bottom to top."""
    with open(path, "rb") as f:
        kind = f.readline().strip()
        assert kind == b"Pf"
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4")
    return np.flipud(data.reshape(h, w))


def real_pair(scene="mouse"):
    need(REAL)
    d = os.path.join(REAL, scene)
    return (
        cv2.imread(os.path.join(d, f"{scene}_left_img.png")),
        cv2.imread(os.path.join(d, f"{scene}_right_img.png")),
        os.path.join(d, f"{scene}_left_img.png"),
        os.path.join(d, f"{scene}_right_img.png"),
    )


def odd_crop(tmp_path):
    """A Middlebury pair cropped to an odd size, as PNG files."""
    need(CONES)
    l = cv2.imread(os.path.join(CONES, "imL.png"))[3:260, 5:338]
    r = cv2.imread(os.path.join(CONES, "imR.png"))[3:260, 5:338]
    lp, rp = str(tmp_path / "l.png"), str(tmp_path / "r.png")
    cv2.imwrite(lp, l)
    cv2.imwrite(rp, r)
    return l, r, lp, rp


def test_disparity_is_the_clis_bit_for_bit_on_an_odd_size(tmp_path):
    l, r, lp, rp = odd_crop(tmp_path)
    cli("disparity", lp, rp, "-o", str(tmp_path / "d.pfm"),
        "--num-disparities", "64")
    want = read_pfm(str(tmp_path / "d.pfm"))
    got = sc.disparity(l, r, num_disparities=64)
    assert got.dtype == np.float32 and got.shape == l.shape[:2]
    assert np.array_equal(got, want, equal_nan=True)
    # A fair share measured, within the range asked for.
    valid = got[np.isfinite(got)]
    assert valid.size > 0.5 * got.size
    assert valid.min() >= 0 and valid.max() < 64


def test_grey_and_non_contiguous_and_read_only_inputs_give_the_same(tmp_path):
    l, r, _, _ = odd_crop(tmp_path)
    base = sc.disparity(l, r, num_disparities=64)
    # A view with a negative stride (not C-contiguous) of a flipped copy,
    # flipped back: the same pixels.
    lf = np.ascontiguousarray(l[:, ::-1])[:, ::-1]
    rf = np.ascontiguousarray(r[:, ::-1])[:, ::-1]
    assert not lf.flags["C_CONTIGUOUS"]
    assert np.array_equal(sc.disparity(lf, rf, num_disparities=64), base,
                          equal_nan=True)
    lr, rr = l.copy(), r.copy()
    lr.flags.writeable = False
    rr.flags.writeable = False
    assert np.array_equal(sc.disparity(lr, rr, num_disparities=64), base,
                          equal_nan=True)
    # The inputs are never written.
    assert np.array_equal(lr, l)


def test_rig_loads_middlebury_and_saves_a_rig_that_loads_the_same(tmp_path):
    need(REAL)
    path = os.path.join(REAL, "calib.txt")
    rig = sc.Rig.load(path)
    # An independent read of calib.txt: cam0=[f 0 cx; 0 f cy; 0 0 1],
    # baseline in mm.
    text = dict(line.strip().split("=", 1) for line in open(path)
                if "=" in line)
    k = np.array([[float(v) for v in row.split()]
                  for row in text["cam0"].strip("[]").split(";")])
    assert np.allclose(rig.K1, k)
    assert rig.baseline_mm == pytest.approx(float(text["baseline"]))
    assert rig.image_size == (int(text["width"]), int(text["height"]))
    out = str(tmp_path / "rig.yaml")
    rig.save(out)
    again = sc.Rig.load(out)
    for name in ("K1", "K2", "R", "T", "P1", "P2", "Q"):
        assert np.allclose(getattr(again, name), getattr(rig, name)), name
    # Read by OpenCV too.
    fs = cv2.FileStorage(out, cv2.FILE_STORAGE_READ)
    assert fs.isOpened()


def test_cloud_matches_opencvs_reprojection():
    l, r, _, _ = real_pair()
    rig = sc.Rig.load(os.path.join(REAL, "calib.txt"))
    d = sc.disparity(l, r, num_disparities=160, min_disparity=64)
    points, colours = sc.cloud(d, l, rig, max_depth_mm=3000)
    assert points.dtype == np.float32 and points.shape[1] == 3
    assert colours.dtype == np.uint8 and colours.shape == points.shape
    xyz = cv2.reprojectImageTo3D(np.nan_to_num(d, nan=-1), rig.Q)
    ok = np.isfinite(d) & (xyz[..., 2] > 0) & (xyz[..., 2] <= 3000)
    assert points.shape[0] == ok.sum()
    # Row-major order, the same points to float precision; colours RGB.
    assert np.allclose(points, xyz[ok], rtol=1e-5, atol=1e-3)
    assert np.array_equal(colours, l[ok][:, ::-1])


def test_objects_are_the_clis_objects_json(tmp_path):
    l, r, lp, rp = real_pair()
    rig_path = os.path.join(REAL, "calib.txt")
    out = str(tmp_path / "objects.json")
    cli("objects", lp, rp, "--rig", rig_path, "--rectified", "-o", out)
    want = json.load(open(out))
    for key in ("left_image", "right_image"):
        want.pop(key, None)
    got = sc.objects(l, r, sc.Rig.load(rig_path), rectified=True)
    assert got == want
    # The mouse: one object about 31 mm tall (measured by hand: 30-33).
    assert len(got["objects"]) == 1
    assert 25 < got["objects"][0]["height_mm"] < 38


def test_run_writes_files_only_when_asked(tmp_path, monkeypatch):
    l, r, _, _ = real_pair("hammer_flat")
    rig = sc.Rig.load(os.path.join(REAL, "calib.txt"))
    monkeypatch.chdir(tmp_path)
    bare = sc.run(l, r, rig, rectified=True)
    assert os.listdir(tmp_path) == []
    stages = {s["stage"]: s for s in bare["stages"]}
    assert stages["objects"]["status"] == "ok"
    out = tmp_path / "run"
    written = sc.run(l, r, rig, str(out), rectified=True)
    on_disk = json.load(open(out / "run.json"))
    assert on_disk["stages"][0]["stage"] == written["stages"][0]["stage"]
    assert [s["stage"] for s in on_disk["stages"]] == list(stages)
    for s in written["stages"]:
        for f in s["outputs"]:
            assert os.path.isfile(f), f


def without_times(j):
    """The JSON less what differs between two runs: times and file paths."""
    if isinstance(j, dict):
        return {k: without_times(v) for k, v in j.items()
                if k not in ("ms", "outputs", "inputs")
                and not k.endswith("_ms") and not k.endswith("_s")}
    if isinstance(j, list):
        return [without_times(v) for v in j]
    return j


def test_run_is_the_clis_run(tmp_path):
    l, r, lp, rp = real_pair("hammer_flat")
    rig_path = os.path.join(REAL, "calib.txt")
    cli("run", lp, rp, "--rig", rig_path, "--rectified", "-o",
        str(tmp_path / "cli"))
    want = json.load(open(tmp_path / "cli" / "run.json"))
    got = sc.run(l, r, sc.Rig.load(rig_path), rectified=True)
    assert [s["status"] for s in got["stages"]] == [
        s["status"] for s in want["stages"]]
    assert without_times(got) == without_times(want)


def test_clean_is_the_clis_clean(tmp_path):
    l, r, _, _ = real_pair()
    rig = sc.Rig.load(os.path.join(REAL, "calib.txt"))
    d = sc.disparity(l, r, num_disparities=160, min_disparity=64)
    points, colours = sc.cloud(d, l, rig, max_depth_mm=1500)
    xyz = str(tmp_path / "in.xyz")
    np.savetxt(xyz, points.astype(np.float64), fmt="%.9g")
    cli("clean", xyz, "-o", str(tmp_path / "out.xyz"), "--voxel-mm", "4",
        "--json", str(tmp_path / "clean.json"))
    want = json.load(open(tmp_path / "clean.json"))
    got_points, _, report = sc.clean(points, None, voxel_mm=4.0)
    assert report["points_out"] == want["points_out"]
    assert [s["points_out"] for s in report["steps"]] == [
        s["points_out"] for s in want["steps"]]
    assert report["table_plane"]["normal"] == pytest.approx(
        want["table_plane"]["normal"], abs=1e-9)
    # The crop and no-table flags as the CLI's.
    cli("clean", xyz, "-o", str(tmp_path / "crop.xyz"), "--no-table",
        "--frame", "camera", "--crop", "-100,-100,700,100,100,900")
    cropped = np.loadtxt(tmp_path / "crop.xyz")[:, :3]
    mine, _, _ = sc.clean(points, None, no_table=True, frame="camera",
                          crop=(-100, -100, 700, 100, 100, 900))
    assert mine.shape == cropped.shape
    assert np.all((mine >= [-100, -100, 700]) & (mine <= [100, 100, 900]))
    out = np.loadtxt(tmp_path / "out.xyz")[:, :3]  # x y z (r g b)
    assert out.shape == got_points.shape
    assert np.allclose(np.sort(out, axis=0), np.sort(got_points, axis=0),
                       atol=1e-3)


def test_calibrate_is_the_clis_calibrate(tmp_path):
    need(CALIB)
    left = sorted(os.path.join(CALIB, f) for f in os.listdir(CALIB)
                  if f.startswith("left"))
    right = sorted(os.path.join(CALIB, f) for f in os.listdir(CALIB)
                   if f.startswith("right"))
    cli("calibrate", "--left", os.path.join(CALIB, "left*.jpg"), "--right",
        os.path.join(CALIB, "right*.jpg"), "--board", "9x6", "--square-mm",
        "25", "--no-uncertainty", "-o", str(tmp_path / "rig.yaml"), "--json",
        str(tmp_path / "cal.json"))
    rig, report = sc.calibrate(left, right, board=(9, 6), square_mm=25.0,
                               uncertainty=False)
    want = json.load(open(tmp_path / "cal.json"))
    want.pop("rig_file")
    assert report == want
    cli_rig = sc.Rig.load(str(tmp_path / "rig.yaml"))
    # Through the YAML file: equal to its printed precision.
    assert np.allclose(rig.K1, cli_rig.K1, rtol=1e-9)
    assert np.allclose(rig.T, cli_rig.T, rtol=1e-9)
    # OpenCV's sample rig: a baseline of about 3.3 squares.
    assert 70 < rig.baseline_mm < 95


def test_calibrate_takes_the_clis_board_types(tmp_path):
    board = ["--board-type", "charuco", "--board", "10x7", "--square-mm",
             "25", "--marker-mm", "18"]
    cli("synth", "boards", "-o", str(tmp_path / "b"), "--views", "10",
        "--width", "640", "--height", "480", "--partly-out-of-view", *board)
    left = sorted(str(p) for p in (tmp_path / "b").glob("left_*.png"))
    right = sorted(str(p) for p in (tmp_path / "b").glob("right_*.png"))
    cli("calibrate", "--left", str(tmp_path / "b" / "left_*.png"), "--right",
        str(tmp_path / "b" / "right_*.png"), *board, "--no-uncertainty",
        "-o", str(tmp_path / "rig.yaml"), "--json", str(tmp_path / "c.json"))
    rig, report = sc.calibrate(left, right, board=(10, 7), square_mm=25.0,
                               board_type="charuco", marker_mm=18.0,
                               uncertainty=False)
    want = json.load(open(tmp_path / "c.json"))
    want.pop("rig_file")
    assert report == want
    assert report["detector"] == "charuco"
    with pytest.raises(ValueError, match="marker-mm"):
        sc.calibrate(left, right, board=(10, 7), board_type="charuco")


@pytest.mark.parametrize("bad", [
    np.zeros((100, 100), np.float32),        # wrong dtype
    np.zeros((1, 1), np.uint8),              # not an image
    np.zeros((100, 100, 2), np.uint8),       # two channels
    np.zeros((4, 100, 100, 3), np.uint8),    # four dimensions
    "left.png",                              # not an array
])
def test_bad_images_raise_value_error(bad):
    good = np.zeros((100, 100), np.uint8)
    with pytest.raises(ValueError):
        sc.disparity(bad, good)


def test_pickled_arrays_are_taken_and_colours_are_not_cast():
    import pickle
    a = pickle.loads(pickle.dumps(np.zeros((64, 80), np.uint8)))
    assert sc.disparity(a, a, num_disparities=16).shape == (64, 80)
    points = np.random.default_rng(1).uniform(0, 100, (500, 3))
    with pytest.raises(ValueError, match="colours: dtype"):
        sc.clean(points.astype(np.float32), np.ones((500, 3), np.float32),
                 no_table=True, frame="camera")
    need(REAL)
    with pytest.raises(ValueError, match="out_dir"):
        sc.run(a, a, sc.Rig.load(os.path.join(REAL, "calib.txt")), "")


def test_mismatched_pair_and_bad_options_raise_value_error():
    a = np.zeros((100, 120), np.uint8)
    with pytest.raises(ValueError, match="a pair has one size"):
        sc.disparity(a, np.zeros((100, 121), np.uint8))
    with pytest.raises(ValueError, match="matcher 'nope'"):
        sc.disparity(a, a, matcher="nope")
    with pytest.raises(ValueError):
        sc.disparity(a, a, num_disparities=0)


def test_failures_raise_stereocell_error_with_the_clis_message(tmp_path):
    with pytest.raises(sc.Error, match="nothing.yaml"):
        sc.Rig.load(str(tmp_path / "nothing.yaml"))
    bad = tmp_path / "bad.yaml"
    bad.write_text("%YAML:1.0\nimage_width: 3\n")
    with pytest.raises(sc.Error, match="bad.yaml"):
        sc.Rig.load(str(bad))
    assert issubclass(sc.Error, Exception)


def test_the_gil_is_released_while_matching(tmp_path):
    l, r, _, _ = odd_crop(tmp_path)
    big_l = cv2.resize(l, None, fx=3, fy=3)
    big_r = cv2.resize(r, None, fx=3, fy=3)
    results = {}

    def work(key):
        results[key] = sc.disparity(big_l, big_r, num_disparities=128)

    t = threading.Thread(target=work, args=("a",))
    t0 = time.monotonic()
    t.start()
    ticks = 0
    while t.is_alive():
        ticks += 1
        time.sleep(0.001)
    t.join()
    elapsed_ms = 1000 * (time.monotonic() - t0)
    # With the GIL held for the whole match this loop would tick once or
    # twice; released, about once a millisecond (a busy machine wakes a
    # sleeper late: a tenth of that is asked).
    assert elapsed_ms > 20
    assert ticks > 0.1 * elapsed_ms
    # Two threads, two pairs, each the single-threaded answer.
    threads = [threading.Thread(target=work, args=(k,)) for k in ("b", "c")]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert np.array_equal(results["b"], results["a"], equal_nan=True)
    assert np.array_equal(results["c"], results["a"], equal_nan=True)


def test_docstrings_name_the_arguments():
    doc = sc.disparity.__doc__
    for name in ("left", "right", "rig", "matcher", "num_disparities",
                 "min_disparity"):
        assert name in doc
    assert "float32" in doc
    assert "height_mm" in sc.objects.__doc__
