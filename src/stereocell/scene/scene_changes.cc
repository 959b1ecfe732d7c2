#include "stereocell/scene/scene_changes.h"

#include "stereocell/core/options.h"

#include <algorithm>
#include <cmath>
#include <tuple>

namespace stereocell::scene {

bool ChangeOptions::Check(std::string* error) const {
  if (!(max_pair_mm > 0)) {
    return ViolatedConstraint(
        error, "ChangeOptions", "max_pair_mm", max_pair_mm, "max_pair_mm > 0");
  }
  if (!(moved_mm > 0 && moved_mm < max_pair_mm)) {
    return ViolatedConstraint(error,
                              "ChangeOptions",
                              "moved_mm",
                              moved_mm,
                              "0 < moved_mm < max_pair_mm");
  }
  if (!(height_mm > 0)) {
    return ViolatedConstraint(
        error, "ChangeOptions", "height_mm", height_mm, "height_mm > 0");
  }
  return true;
}

namespace {

double Apart(const SceneObject& a, const SceneObject& b) {
  if (a.top_camera_mm && b.top_camera_mm) {
    return cv::norm(*a.top_camera_mm - *b.top_camera_mm);
  }
  return cv::norm(a.centre_mm - b.centre_mm);
}

}  // namespace

SceneChanges CompareScenes(const StageScene& previous,
                           const StageScene& current,
                           const ChangeOptions& o) {
  CheckOptionsOrThrow(o);
  const auto& a = previous.objects;
  const auto& b = current.objects;
  // Every same-class pair within reach, and any pair in place (within
  // moved_mm, its height within height_mm: the class of one top wavers
  // between frames under noise, 0.8 of the tops of a rendered textured
  // sequence kept theirs); nearest first; greedy: each object paired at
  // most once (a handful of objects: no need for an optimal assignment,
  // and the nearest pairs are the unambiguous ones).
  std::vector<std::tuple<double, int, int>> pairs;
  for (int i = 0; i < static_cast<int>(a.size()); ++i) {
    for (int j = 0; j < static_cast<int>(b.size()); ++j) {
      const double d = Apart(a[i], b[j]);
      const bool in_place =
          d <= o.moved_mm &&
          std::abs(a[i].height_mm - b[j].height_mm) <= o.height_mm;
      if ((a[i].cls == b[j].cls && d <= o.max_pair_mm) || in_place) {
        pairs.emplace_back(d, i, j);
      }
    }
  }
  std::sort(pairs.begin(), pairs.end());
  SceneChanges out;
  out.previous_of.assign(b.size(), -1);
  std::vector<bool> taken(a.size(), false);
  for (const auto& [d, i, j] : pairs) {
    if (taken[i] || out.previous_of[j] >= 0) continue;
    taken[i] = true;
    out.previous_of[j] = i;
  }
  for (int j = 0; j < static_cast<int>(b.size()); ++j) {
    const int i = out.previous_of[j];
    if (i >= 0 && Apart(a[i], b[j]) <= o.moved_mm &&
        std::abs(a[i].height_mm - b[j].height_mm) <= o.height_mm) {
      ++out.unchanged;
      continue;
    }
    ObjectChange c;
    c.kind = i >= 0 ? "moved" : "added";
    c.object = j;
    c.previous = i;
    c.cls = b[j].cls;
    if (i >= 0) c.from_mm = a[i].centre_mm;
    c.to_mm = b[j].centre_mm;
    c.height_mm = b[j].height_mm;
    out.changes.push_back(c);
  }
  std::stable_sort(out.changes.begin(),
                   out.changes.end(),
                   [](const ObjectChange& p, const ObjectChange& q) {
                     return p.kind == "moved" && q.kind != "moved";
                   });
  for (int i = 0; i < static_cast<int>(a.size()); ++i) {
    if (taken[i]) continue;
    ObjectChange c;
    c.kind = "removed";
    c.previous = i;
    c.cls = a[i].cls;
    c.from_mm = a[i].centre_mm;
    c.height_mm = a[i].height_mm;
    out.changes.push_back(c);
  }
  return out;
}

nlohmann::json SceneChangesJson(const SceneChanges& changes) {
  nlohmann::json j = nlohmann::json::array();
  for (const ObjectChange& c : changes.changes) {
    nlohmann::json e = {{"kind", c.kind},
                        {"object", c.object},
                        {"previous", c.previous},
                        {"class", c.cls},
                        {"height_mm", c.height_mm}};
    if (c.previous >= 0) e["from_mm"] = {c.from_mm.x, c.from_mm.y};
    if (c.object >= 0) e["to_mm"] = {c.to_mm.x, c.to_mm.y};
    j.push_back(e);
  }
  return j;
}

}  // namespace stereocell::scene
