// The Python module `stereocell`: the CLI's stages as functions on numpy
// arrays, with the CLI's flags as keyword arguments and the same defaults.
// Each function calls the code the CLI calls (the same options, the same
// library functions, the JSON the CLI writes), so that its results are
// the CLI's bit for bit. The GIL is released while the C++ works.
#include "stereocell/calib/calib_report.h"
#include "stereocell/calib/image_pairs.h"
#include "stereocell/calib/stereo_calibration.h"
#include "stereocell/cloud/clean.h"
#include "stereocell/cloud/point_cloud.h"
#include "stereocell/core/error.h"
#include "stereocell/core/options.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/rig_file.h"
#include "stereocell/io/rig_yaml.h"
#include "stereocell/objects/stage_pipeline.h"
#include "stereocell/objects/table_plane.h"
#include "stereocell/pipeline/chain.h"
#include "stereocell/rectify/rectification.h"
#include "stereocell/stereo/matcher.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "apps/stereocell/stereo_input.h"
#include <array>
#include <optional>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <string>
#include <vector>

namespace py = pybind11;

namespace stereocell::python {
namespace {

// A dict (list, number, ...) of a JSON value, through Python's own json.
py::object ToPython(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

// An 8-bit image argument as a cv::Mat header over the array's memory (no
// copy when it is C-contiguous; a contiguous copy otherwise). `keep`
// holds the array while the header is in use. HxW grey or HxWx3 BGR (x4
// BGRA is turned into BGR, as the CLI does).
cv::Mat ImageArg(const py::object& obj, const char* name, py::array* keep) {
  if (!py::isinstance<py::array>(obj)) {
    throw py::value_error(std::string(name) +
                          ": expected a numpy array (HxW or HxWx3 uint8), "
                          "got " +
                          py::str(obj.get_type()).cast<std::string>());
  }
  py::array a = py::reinterpret_borrow<py::array>(obj);
  if (a.dtype().num() != py::dtype::of<uint8_t>().num()) {
    throw py::value_error(std::string(name) + ": dtype " +
                          py::str(a.dtype()).cast<std::string>() +
                          ", expected uint8 (as cv2.imread gives)");
  }
  const int channels = a.ndim() == 2 ? 1 : a.ndim() == 3 ? a.shape(2) : 0;
  if (channels != 1 && channels != 3 && channels != 4) {
    throw py::value_error(std::string(name) +
                          ": expected HxW or HxWx3 (BGR), got " +
                          std::to_string(a.ndim()) + " dimensions");
  }
  if (a.shape(0) < kMinImageSide || a.shape(1) < kMinImageSide ||
      a.shape(0) > kMaxImageSide || a.shape(1) > kMaxImageSide) {
    throw py::value_error(
        std::string(name) + ": " + std::to_string(a.shape(1)) + "x" +
        std::to_string(a.shape(0)) + " is not an image size (each side " +
        std::to_string(kMinImageSide) + " to " + std::to_string(kMaxImageSide) +
        " px)");
  }
  *keep = py::array_t<uint8_t, py::array::c_style>::ensure(a);
  if (!*keep) throw py::error_already_set();
  // The library never writes into its inputs: a read-only array is
  // taken as it is.
  cv::Mat m(static_cast<int>(keep->shape(0)),
            static_cast<int>(keep->shape(1)),
            CV_8UC(channels),
            const_cast<void*>(keep->data()));
  if (channels == 4) {
    cv::Mat bgr;
    cv::cvtColor(m, bgr, cv::COLOR_BGRA2BGR);
    return bgr;
  }
  return m;
}

// A float32 HxW array (a disparity map) as a cv::Mat header.
cv::Mat FloatArg(const py::object& obj, const char* name, py::array* keep) {
  if (!py::isinstance<py::array>(obj)) {
    throw py::value_error(std::string(name) +
                          ": expected a float32 HxW numpy array");
  }
  py::array a = py::reinterpret_borrow<py::array>(obj);
  if (a.dtype().num() != py::dtype::of<float>().num() || a.ndim() != 2) {
    throw py::value_error(std::string(name) + ": expected float32 HxW, got " +
                          py::str(a.dtype()).cast<std::string>() + " with " +
                          std::to_string(a.ndim()) + " dimensions");
  }
  *keep = py::array_t<float, py::array::c_style>::ensure(a);
  if (!*keep) throw py::error_already_set();
  return cv::Mat(static_cast<int>(keep->shape(0)),
                 static_cast<int>(keep->shape(1)),
                 CV_32F,
                 const_cast<void*>(keep->data()));
}

// A cv::Mat as a numpy array that owns it (no copy).
py::array ToArray(const cv::Mat& in) {
  cv::Mat m = in.isContinuous() ? in : in.clone();
  auto* owner = new cv::Mat(m);
  py::capsule free(owner, [](void* p) { delete static_cast<cv::Mat*>(p); });
  std::vector<py::ssize_t> shape = {m.rows, m.cols};
  if (m.channels() > 1) shape.push_back(m.channels());
  py::dtype dtype = m.depth() == CV_8U    ? py::dtype::of<uint8_t>()
                    : m.depth() == CV_32F ? py::dtype::of<float>()
                    : m.depth() == CV_16U ? py::dtype::of<uint16_t>()
                                          : py::dtype::of<double>();
  return py::array(dtype, shape, owner->data, free);
}

py::array ToArray(const cv::Matx33d& m) {
  py::array_t<double> a({3, 3});
  auto r = a.mutable_unchecked<2>();
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) r(i, k) = m(i, k);
  }
  return a;
}

template <int R, int C>
py::array ToArray(const cv::Matx<double, R, C>& m) {
  py::array_t<double> a({R, C});
  auto r = a.mutable_unchecked<2>();
  for (int i = 0; i < R; ++i) {
    for (int k = 0; k < C; ++k) r(i, k) = m(i, k);
  }
  return a;
}

// A cloud as (points (N, 3) float32, colours (N, 3) uint8 RGB; zeros
// without colours).
py::tuple ToArrays(const PointSet& points) {
  const auto n = static_cast<py::ssize_t>(points.size());
  py::array_t<float> xyz({n, py::ssize_t{3}});
  py::array_t<uint8_t> rgb({n, py::ssize_t{3}});
  auto x = xyz.mutable_unchecked<2>();
  auto c = rgb.mutable_unchecked<2>();
  for (py::ssize_t k = 0; k < n; ++k) {
    const auto i = static_cast<std::size_t>(k);
    x(k, 0) = points.points[i].x;
    x(k, 1) = points.points[i].y;
    x(k, 2) = points.points[i].z;
    for (int ch = 0; ch < 3; ++ch) {
      c(k, ch) = points.has_colours() ? points.colours[i][ch] : 0;
    }
  }
  return py::make_tuple(xyz, rgb);
}

void CheckPair(const cv::Mat& left, const cv::Mat& right) {
  if (left.size() != right.size() || left.type() != right.type()) {
    throw py::value_error(
        "left is " + std::to_string(left.cols) + "x" +
        std::to_string(left.rows) + "x" + std::to_string(left.channels()) +
        " but right is " + std::to_string(right.cols) + "x" +
        std::to_string(right.rows) + "x" + std::to_string(right.channels()) +
        ": a pair has one size and one pixel format");
  }
}

StereoRig Rectified(const StereoRig& rig) {
  return rig.has_rectification ? rig : rectify::WithRectification({}, rig);
}

// The matcher as the CLI's flags make it (no config file: every value
// given).
stereo::MatcherSpec Spec(const std::string& matcher,
                         int num_disparities,
                         int min_disparity,
                         bool wls) {
  const std::vector<std::string>& names = stereo::MatcherNames();
  if (std::find(names.begin(), names.end(), matcher) == names.end()) {
    std::string known;
    for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
    throw py::value_error("matcher '" + matcher + "' is not one of " + known);
  }
  if (num_disparities < 1 || num_disparities > 1024) {
    throw py::value_error("num_disparities " + std::to_string(num_disparities) +
                          " is outside [1, 1024]");
  }
  cli::MatcherFlags flags;
  flags.matcher = matcher;
  flags.num_disparities = num_disparities;
  flags.min_disparity = min_disparity;
  stereo::MatcherSpec spec = cli::ResolveMatcherSpec(flags);
  spec.wls = wls;
  return spec;
}

std::pair<cv::Mat, cv::Mat> RectifyImages(const cv::Mat& left,
                                          const cv::Mat& right,
                                          const StereoRig& rig) {
  rectify::CheckPairSize(rig.image_size, left, right, "left", "right");
  const rectify::RectifiedPair rect = rectify::RectifyPair(
      rectify::BuildRectifyMaps(rig), left, right, "left", "right");
  return {rect.left, rect.right};
}

cli::StageFlags StageArgs(double stage_distance_mm,
                          double max_height_mm,
                          const std::optional<std::string>& table,
                          const std::optional<std::string>& table_plane) {
  cli::StageFlags s;
  s.stage_distance_mm = stage_distance_mm;
  s.max_height_mm = max_height_mm;
  if (table) s.table = *table;
  if (table_plane) s.table_plane = *table_plane;
  return s;
}

}  // namespace

PYBIND11_MODULE(stereocell, m) {
  m.doc() =
      "stereocell: a stereo rig over a work table -> rectified images, "
      "disparity, a metric point cloud (mm, left rectified camera frame), "
      "the objects on the table and a cube model.\n\n"
      "Images are numpy arrays as cv2.imread gives them (HxW or HxWx3 "
      "uint8, BGR); disparity is float32 HxW, NaN where unmeasured; clouds "
      "are (N, 3) float32 mm with (N, 3) uint8 RGB colours.";

  static py::exception<Error> error(m, "Error");
  // pybind11 takes a void (*)(std::exception_ptr): by value.
  // NOLINTNEXTLINE(performance-unnecessary-value-param)
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InvalidArgument& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const Error& e) {
      error(e.what());
    } catch (const cv::Exception& e) {
      error(e.what());
    }
  });

  py::class_<StereoRig>(m,
                        "Rig",
                        "A calibrated stereo rig (rig.yaml or a Middlebury "
                        "calib.txt). Millimetres and pixels.")
      .def_static(
          "load",
          [](const std::string& path) { return io::ReadAnyRig(path); },
          py::arg("path"),
          "Reads rig.yaml (from calibrate) or a Middlebury calib.txt.")
      .def(
          "save",
          [](const StereoRig& rig, const std::string& path) {
            io::OutputSet outputs({});
            outputs.Add(path);
            outputs.Write(path, [&](const std::string& temp) {
              io::WriteRigYaml(temp, Rectified(rig));
            });
            outputs.Commit();
          },
          py::arg("path"),
          "Writes the rig as rig.yaml (with its rectification), atomically.")
      .def_property_readonly(
          "image_size",
          [](const StereoRig& r) {
            return py::make_tuple(r.image_size.width, r.image_size.height);
          },
          "(width, height) in pixels")
      .def_property_readonly(
          "K1",
          [](const StereoRig& r) { return ToArray(r.left.camera_matrix); },
          "left camera matrix (3x3, px)")
      .def_property_readonly(
          "K2",
          [](const StereoRig& r) { return ToArray(r.right.camera_matrix); },
          "right camera matrix (3x3, px)")
      .def_property_readonly(
          "D1",
          [](const StereoRig& r) { return ToArray(r.left.distortion.clone()); },
          "left distortion (1xN, OpenCV's order)")
      .def_property_readonly(
          "D2",
          [](const StereoRig& r) {
            return ToArray(r.right.distortion.clone());
          },
          "right distortion (1xN, OpenCV's order)")
      .def_property_readonly(
          "R",
          [](const StereoRig& r) {
            return ToArray(r.right_from_left_rotation);
          },
          "rotation from the left camera's frame to the right's")
      .def_property_readonly(
          "T",
          [](const StereoRig& r) {
            py::array_t<double> t(3);
            for (int i = 0; i < 3; ++i) {
              t.mutable_at(i) = r.right_from_left_translation_mm[i];
            }
            return t;
          },
          "translation from the left camera's frame to the right's (mm)")
      .def_property_readonly(
          "baseline_mm", &StereoRig::baseline_mm, "between the optical centres")
      .def_property_readonly(
          "P1",
          [](const StereoRig& r) {
            return ToArray(Rectified(r).rectification.projection_left);
          },
          "left rectified projection (3x4)")
      .def_property_readonly(
          "P2",
          [](const StereoRig& r) {
            return ToArray(Rectified(r).rectification.projection_right);
          },
          "right rectified projection (3x4)")
      .def_property_readonly(
          "Q",
          [](const StereoRig& r) {
            return ToArray(Rectified(r).rectification.disparity_to_depth);
          },
          "disparity-to-depth matrix (4x4, mm)")
      .def("__repr__", [](const StereoRig& r) {
        return "<stereocell.Rig " + std::to_string(r.image_size.width) + "x" +
               std::to_string(r.image_size.height) + ", baseline " +
               std::to_string(r.baseline_mm()) + " mm>";
      });

  m.def(
      "calibrate",
      [](const std::vector<std::string>& left_paths,
         const std::vector<std::string>& right_paths,
         std::pair<int, int> board,
         double square_mm,
         const std::string& detector,
         double max_rms_px,
         double alpha,
         bool uncertainty,
         bool swap,
         const std::string& board_type,
         double marker_mm,
         const std::string& dictionary) {
        calib::CalibOptions options;
        if (!(square_mm > 0)) {
          throw py::value_error("square_mm must be positive");
        }
        options.board = calib::MakeBoardSpec(
            calib::ParseBoardType(board_type),
            std::to_string(board.first) + "x" + std::to_string(board.second),
            square_mm,
            marker_mm,
            dictionary);
        if (detector != "auto" && detector != "classic" && detector != "sb") {
          throw py::value_error("detector '" + detector +
                                "' is not one of auto, classic, sb");
        }
        options.detector =
            detector == "classic" ? calib::DetectorChoice::kClassic
            : detector == "sb"    ? calib::DetectorChoice::kSectorBased
                                  : calib::DetectorChoice::kAuto;
        options.max_rms_px = max_rms_px;
        options.estimate_uncertainty = uncertainty;
        options.quiet = true;
        rectify::RectifyOptions rectify_options;
        rectify_options.alpha = alpha;
        CheckOptionsOrThrow(rectify_options);
        StereoRig rig;
        nlohmann::json report;
        {
          py::gil_scoped_release release;
          const auto pairs =
              calib::LoadImagePairs(swap ? right_paths : left_paths,
                                    swap ? left_paths : right_paths,
                                    true);
          calib::CalibSummary summary;
          rig = calib::CalibrateStereo(options, pairs, &summary);
          if (!summary.usable) {
            throw InvalidInput(summary.message + "; no rig");
          }
          rig = rectify::WithRectification(rectify_options, rig);
          report = calib::CalibSummaryToJson(summary, rig);
        }
        return py::make_tuple(py::cast(rig), ToPython(report));
      },
      py::arg("left_paths"),
      py::arg("right_paths"),
      py::arg("board") = std::pair<int, int>(9, 6),
      py::arg("square_mm") = 25.0,
      py::arg("detector") = "auto",
      py::arg("max_rms_px") = 1.0,
      py::arg("alpha") = 0.0,
      py::arg("uncertainty") = true,
      py::arg("swap") = false,
      py::arg("board_type") = "chessboard",
      py::arg("marker_mm") = 0.0,
      py::arg("dictionary") = "DICT_5X5_100",
      "Stereo calibration from board pairs (files, paired in order; "
      "board in INNER corners, COLSxROWS; board_type 'charuco' counts "
      "squares and needs marker_mm and its ArUco dictionary, 'circles' and "
      "'acircles' count circles as OpenCV does, square_mm their spacing) -> "
      "(rig, report), report being "
      "the dict `calibrate --json` writes. Raises stereocell.Error when "
      "the rig is not usable (stereo RMS above max_rms_px, too few pairs).");

  m.def(
      "rectify",
      [](const py::object& left,
         const py::object& right,
         const StereoRig& rig) {
        py::array kl, kr;
        const cv::Mat l = ImageArg(left, "left", &kl);
        const cv::Mat r = ImageArg(right, "right", &kr);
        CheckPair(l, r);
        std::pair<cv::Mat, cv::Mat> out;
        {
          py::gil_scoped_release release;
          out = RectifyImages(l, r, Rectified(rig));
        }
        return py::make_tuple(ToArray(out.first), ToArray(out.second));
      },
      py::arg("left"),
      py::arg("right"),
      py::arg("rig"),
      "The pair rectified with the rig -> (left_rect, right_rect).");

  m.def(
      "disparity",
      [](const py::object& left,
         const py::object& right,
         const std::optional<StereoRig>& rig,
         const std::string& matcher,
         int num_disparities,
         int min_disparity,
         bool wls) {
        py::array kl, kr;
        cv::Mat l = ImageArg(left, "left", &kl);
        cv::Mat r = ImageArg(right, "right", &kr);
        CheckPair(l, r);
        const stereo::MatcherSpec spec =
            Spec(matcher, num_disparities, min_disparity, wls);
        cv::Mat d;
        {
          py::gil_scoped_release release;
          if (rig) std::tie(l, r) = RectifyImages(l, r, Rectified(*rig));
          d = stereo::MakeMatcher(spec)->Compute(l, r, nullptr);
        }
        return ToArray(d);
      },
      py::arg("left"),
      py::arg("right"),
      py::arg("rig") = py::none(),
      py::arg("matcher") = "sgm",
      py::arg("num_disparities") = 128,
      py::arg("min_disparity") = 0,
      py::arg("wls") = false,
      "Dense disparity of a rectified pair (rectified here first when a rig "
      "is given) -> float32 HxW, px, NaN where there is no estimate.");

  m.def(
      "cloud",
      [](const py::object& disparity,
         const py::object& left,
         const StereoRig& rig,
         double max_depth_mm) {
        py::array kd, kl;
        const cv::Mat d = FloatArg(disparity, "disparity", &kd);
        const cv::Mat l = ImageArg(left, "left", &kl);
        if (d.size() != l.size()) {
          throw py::value_error("disparity is " + std::to_string(d.cols) + "x" +
                                std::to_string(d.rows) + " but left is " +
                                std::to_string(l.cols) + "x" +
                                std::to_string(l.rows));
        }
        if (!(max_depth_mm > 0)) {
          throw py::value_error("max_depth_mm must be positive");
        }
        PointSet points;
        {
          py::gil_scoped_release release;
          const StereoRig r = Rectified(rig);
          points = cloud::Flatten(
              cloud::Reproject(
                  d, r.rectification.disparity_to_depth, l, max_depth_mm),
              cv::Mat());
        }
        return ToArrays(points);
      },
      py::arg("disparity"),
      py::arg("left"),
      py::arg("rig"),
      py::arg("max_depth_mm") = 1e7,
      "The metric cloud of a disparity map over the left rectified image "
      "-> (points (N, 3) float32 mm, left rectified frame; colours (N, 3) "
      "uint8 RGB).");

  m.def(
      "objects",
      [](const py::object& left,
         const py::object& right,
         const StereoRig& rig_in,
         bool rectified,
         double stage_distance_mm,
         double max_height_mm,
         const std::optional<std::string>& table,
         const std::optional<std::string>& table_plane,
         bool no_dense,
         const std::string& matcher,
         std::optional<int> num_disparities,
         int min_disparity) {
        py::array kl, kr;
        cv::Mat l = ImageArg(left, "left", &kl);
        cv::Mat r = ImageArg(right, "right", &kr);
        CheckPair(l, r);
        const StereoRig rig = Rectified(rig_in);
        objects::StagePipelineOptions options;
        cli::ApplyStageFlags(
            StageArgs(stage_distance_mm, max_height_mm, table, table_plane),
            &options,
            rig);
        options.dense = !no_dense;
        options.matcher =
            Spec(matcher, num_disparities.value_or(128), min_disparity, false);
        options.fixed_range = num_disparities.has_value();
        options.quiet = true;
        nlohmann::json j;
        {
          py::gil_scoped_release release;
          if (!rectified) std::tie(l, r) = RectifyImages(l, r, rig);
          const objects::StagePipelineResult run =
              objects::FindStageObjects(l, r, rig, options, "left");
          j = objects::StagePipelineJson(run, rig);
        }
        return ToPython(j);
      },
      py::arg("left"),
      py::arg("right"),
      py::arg("rig"),
      py::kw_only(),
      py::arg("rectified") = false,
      py::arg("stage_distance_mm") = 0.0,
      py::arg("max_height_mm") = 450.0,
      py::arg("table") = py::none(),
      py::arg("table_plane") = py::none(),
      py::arg("no_dense") = false,
      py::arg("matcher") = "sgm",
      py::arg("num_disparities") = py::none(),
      py::arg("min_disparity") = 0,
      "The objects on the table -> the dict of objects.json (the table "
      "plane, each object's class, centre, height_mm). `table`: a "
      "table.yaml from `stereocell table`; `table_plane`: a JSON with the "
      "plane; neither: the plane is measured from the pair. "
      "num_disparities fixes the matcher's range (else it follows the "
      "table).");

  m.def(
      "run",
      [](const py::object& left,
         const py::object& right,
         const StereoRig& rig,
         const std::optional<std::string>& out_dir,
         bool rectified,
         double stage_distance_mm,
         double max_height_mm,
         const std::optional<std::string>& table,
         const std::optional<std::string>& table_plane,
         const std::string& matcher,
         std::optional<int> num_disparities,
         int min_disparity,
         double cube_mm,
         const std::string& mode,
         int max_cubes,
         bool no_repair,
         int build_overhang,
         int release_interval) {
        py::array kl, kr;
        const cv::Mat l = ImageArg(left, "left", &kl);
        const cv::Mat r = ImageArg(right, "right", &kr);
        CheckPair(l, r);
        if (mode != "heightmap" && mode != "occupancy") {
          throw py::value_error("mode '" + mode +
                                "' is not one of heightmap, occupancy");
        }
        pipeline::ChainOptions o;
        o.rectified = rectified;
        cli::ApplyStageFlags(
            StageArgs(stage_distance_mm, max_height_mm, table, table_plane),
            &o.objects,
            Rectified(rig));
        o.objects.matcher =
            Spec(matcher, num_disparities.value_or(128), min_disparity, false);
        o.objects.fixed_range = num_disparities.has_value();
        o.cubes.cube_mm = cube_mm;
        o.cubes.mode = mode == "occupancy" ? cubes::CubeMode::kOccupancy
                                           : cubes::CubeMode::kHeightmap;
        o.cubes.max_cubes = max_cubes;
        o.repair_enabled = !no_repair;
        o.assembly.build_rule.max_overhang = build_overhang;
        o.assembly.release_interval = release_interval;
        o.assembly.final_rule = o.repair.rule;
        o.quiet = true;
        std::string why;
        if (!o.Check(&why)) throw InvalidConfiguration(why);
        nlohmann::json j;
        {
          py::gil_scoped_release release;
          if (out_dir) {
            if (out_dir->empty()) {
              throw InvalidConfiguration(
                  "out_dir is empty: give a folder or None");
            }
            io::OutputSet outputs({});
            const std::string run_json = *out_dir + "/run.json";
            outputs.Add(run_json);
            const pipeline::ChainResult result =
                pipeline::RunChain(l, r, rig, o, *out_dir, &outputs, "left");
            j = result.RunJson();
            outputs.Write(run_json, [&](const std::string& temp) {
              io::WriteFileAtomically(temp, j.dump(2) + "\n");
            });
            outputs.Commit();
          } else {
            j = pipeline::RunChain(l, r, rig, o, "", nullptr, "left").RunJson();
          }
        }
        return ToPython(j);
      },
      py::arg("left"),
      py::arg("right"),
      py::arg("rig"),
      py::arg("out_dir") = py::none(),
      py::kw_only(),
      py::arg("rectified") = false,
      py::arg("stage_distance_mm") = 0.0,
      py::arg("max_height_mm") = 450.0,
      py::arg("table") = py::none(),
      py::arg("table_plane") = py::none(),
      py::arg("matcher") = "sgm",
      py::arg("num_disparities") = py::none(),
      py::arg("min_disparity") = 0,
      py::arg("cube_mm") = 10.0,
      py::arg("mode") = "heightmap",
      py::arg("max_cubes") = 20000,
      py::arg("no_repair") = false,
      py::arg("build_overhang") = 2,
      py::arg("release_interval") = 1,
      "The whole chain (rectify, disparity, cloud, clean, objects, scene, "
      "cubes, assemble) -> the dict of run.json: each stage's status, "
      "summary and time. Files are written into out_dir only when it is "
      "given.");

  m.def(
      "clean",
      [](const py::array_t<float>& points,
         const std::optional<py::array>& colours_in,
         double voxel_mm,
         int outlier_neighbours,
         double outlier_std,
         int radius_points,
         double radius_mm,
         double table_band_mm,
         double table_tilt_deg,
         int remove_walls,
         bool remove_table,
         const std::optional<std::string>& table,
         bool no_table,
         const std::string& frame,
         const std::optional<std::array<double, 6>>& crop) {
        if (points.ndim() != 2 || points.shape(1) != 3) {
          throw py::value_error("points: expected (N, 3) float32 mm");
        }
        std::optional<py::array_t<uint8_t, py::array::c_style>> colours;
        if (colours_in) {
          if (colours_in->dtype().num() != py::dtype::of<uint8_t>().num()) {
            throw py::value_error(
                "colours: dtype " +
                py::str(colours_in->dtype()).cast<std::string>() +
                ", expected uint8");
          }
          colours =
              py::array_t<uint8_t, py::array::c_style>::ensure(*colours_in);
        }
        if (colours && (colours->ndim() != 2 || colours->shape(1) != 3 ||
                        colours->shape(0) != points.shape(0))) {
          throw py::value_error("colours: expected (N, 3) uint8, one a point");
        }
        if (frame != "table" && frame != "camera" && frame != "min-corner") {
          throw py::value_error("frame '" + frame +
                                "' is not one of table, camera, min-corner");
        }
        PointSet in;
        const auto p = points.unchecked<2>();
        for (py::ssize_t i = 0; i < points.shape(0); ++i) {
          if (!std::isfinite(p(i, 0)) || !std::isfinite(p(i, 1)) ||
              !std::isfinite(p(i, 2))) {
            continue;
          }
          in.points.emplace_back(p(i, 0), p(i, 1), p(i, 2));
          if (colours) {
            const auto c = colours->unchecked<2>();
            in.colours.emplace_back(c(i, 0), c(i, 1), c(i, 2));
          }
        }
        cloud::CleanOptions o;
        o.voxel_mm = voxel_mm;
        o.outlier_neighbours = outlier_neighbours;
        o.outlier_std_ratio = outlier_std;
        o.radius_min_points = radius_points;
        o.radius_mm = radius_mm;
        o.table.distance_mm = table_band_mm;
        o.table.max_tilt_deg = table_tilt_deg;
        o.remove_walls = remove_walls;
        o.remove_table = remove_table;
        if (no_table) o.fit_table = false;
        if (table) {
          const objects::TablePlane t = objects::ReadTableFile(*table, nullptr);
          o.given_table = t.plane;
          o.given_frame = t.frame;
        }
        if (crop) {
          const auto& c = *crop;
          o.crop = cv::Vec6d(c[0], c[1], c[2], c[3], c[4], c[5]);
        }
        o.frame = frame == "table"    ? cloud::CleanFrame::kTable
                  : frame == "camera" ? cloud::CleanFrame::kCamera
                                      : cloud::CleanFrame::kMinCorner;
        CheckOptionsOrThrow(o);
        cloud::CleanResult result;
        {
          py::gil_scoped_release release;
          result = cloud::Clean(in, o);
        }
        const std::size_t n = result.cloud.size();
        const py::tuple arrays = ToArrays(result.cloud);
        nlohmann::json report = cloud::CleanResultJson(result, in.frame);
        report["points_in"] = in.size();
        report["points_out"] = n;
        return py::make_tuple(arrays[0], arrays[1], ToPython(report));
      },
      py::arg("points"),
      py::arg("colours") = py::none(),
      py::kw_only(),
      py::arg("voxel_mm") = 0.0,
      py::arg("outlier_neighbours") = 0,
      py::arg("outlier_std") = cloud::CleanOptions().outlier_std_ratio,
      py::arg("radius_points") = 0,
      py::arg("radius_mm") = cloud::CleanOptions().radius_mm,
      py::arg("table_band_mm") = cloud::CleanOptions().table.distance_mm,
      py::arg("table_tilt_deg") = cloud::CleanOptions().table.max_tilt_deg,
      py::arg("remove_walls") = 0,
      py::arg("remove_table") = false,
      py::arg("table") = py::none(),
      py::arg("no_table") = false,
      py::arg("frame") = "table",
      py::arg("crop") = py::none(),
      "Cleans a cloud as `stereocell clean` does (voxel downsampling, "
      "statistical outliers, the table plane, its frame) -> (points, "
      "colours, report), report the dict of `clean --json`'s steps, "
      "table_plane, frame and final_from_input.");
}

}  // namespace stereocell::python
