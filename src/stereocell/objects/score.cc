#include "stereocell/objects/score.h"

#include "stereocell/core/error.h"
#include "stereocell/objects/assignment.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

namespace stereocell::objects {
namespace {

cv::Matx33d MatrixFrom(const nlohmann::json& j) {
  cv::Matx33d m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = j.at(r).at(c).get<double>();
  }
  return m;
}

}  // namespace

nlohmann::json ScoreObjects(const nlohmann::json& truth,
                            const nlohmann::json& found,
                            double gate_mm,
                            const std::string& truth_name,
                            const std::string& objects_name) {
  struct Item {
    std::string cls;
    cv::Point2d xy;
    double height = 0;
  };
  std::vector<Item> t, f;
  try {
    for (const auto& o : truth.at("objects")) {
      const auto& c = o.at("top_centre_mm");
      t.push_back({o.at("top_shape").get<std::string>(),
                   {c[0].get<double>(), c[1].get<double>()},
                   o.at("height_mm").get<double>()});
    }
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInput("'" + truth_name + "': not a truth file (" + e.what() +
                       ")");
  }
  try {
    // Our top centres into the truth's table frame when both frames are
    // known (rectified left -> left -> truth table), else our table frame.
    const bool frames = truth.contains("table_from_left") &&
                        found.contains("frames") &&
                        found.at("frames").contains("rect_left_from_left");
    cv::Matx33d r1, r_tl;
    cv::Vec3d t_tl;
    if (frames) {
      r1 = MatrixFrom(found.at("frames").at("rect_left_from_left"));
      r_tl = MatrixFrom(truth.at("table_from_left").at("rotation"));
      const auto& tt = truth.at("table_from_left").at("translation_mm");
      t_tl = {tt[0].get<double>(), tt[1].get<double>(), tt[2].get<double>()};
    }
    for (const auto& o : found.at("objects")) {
      cv::Point2d xy;
      if (frames) {
        const auto& c = o.at("top_centre_camera_mm");
        const cv::Vec3d rect(
            c[0].get<double>(), c[1].get<double>(), c[2].get<double>());
        const cv::Vec3d table = r_tl * (r1.t() * rect) + t_tl;
        xy = {table[0], table[1]};
      } else {
        const auto& c = o.at("centre_mm");
        xy = {c[0].get<double>(), c[1].get<double>()};
      }
      f.push_back({o.at("class").get<std::string>(),
                   xy,
                   o.at("height_mm").get<double>()});
    }
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInput("'" + objects_name + "': not an objects file (" +
                       e.what() + ")");
  }
  // One-to-one by top-centre distance within the gate.
  constexpr double kForbidden = 1e9;
  std::vector<std::vector<double>> cost(t.size(),
                                        std::vector<double>(f.size()));
  for (std::size_t i = 0; i < t.size(); ++i) {
    for (std::size_t k = 0; k < f.size(); ++k) {
      const double d = cv::norm(t[i].xy - f[k].xy);
      cost[i][k] = d <= gate_mm ? d : kForbidden;
    }
  }
  const std::vector<int> pair = SolveAssignment(cost, kForbidden);
  int matched = 0, same_class = 0;
  double height_sum = 0, height_max = 0, centre_sum = 0;
  nlohmann::json per = nlohmann::json::array();
  for (std::size_t i = 0; i < t.size(); ++i) {
    nlohmann::json row = {{"truth_class", t[i].cls},
                          {"truth_height_mm", t[i].height}};
    if (pair[i] >= 0) {
      const Item& o = f[pair[i]];
      ++matched;
      same_class += o.cls == t[i].cls;
      const double dh = std::abs(o.height - t[i].height);
      height_sum += dh;
      height_max = std::max(height_max, dh);
      centre_sum += cv::norm(o.xy - t[i].xy);
      row["class"] = o.cls;
      row["height_error_mm"] = o.height - t[i].height;
      row["centre_error_mm"] = cv::norm(o.xy - t[i].xy);
    }
    per.push_back(row);
  }
  const double recall = t.empty() ? 1.0 : matched / double(t.size());
  const double precision = f.empty() ? 1.0 : matched / double(f.size());
  const double n = std::max(1, matched);
  nlohmann::json e = {{"truth_objects", t.size()},
                      {"found_objects", f.size()},
                      {"matched", matched},
                      {"recall", recall},
                      {"precision", precision},
                      {"class_accuracy", same_class / n},
                      {"mean_height_error_mm", height_sum / n},
                      {"max_height_error_mm", height_max},
                      {"mean_centre_error_mm", centre_sum / n},
                      {"per_object", per}};
  return e;
}

}  // namespace stereocell::objects
