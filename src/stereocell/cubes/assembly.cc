#include "stereocell/cubes/assembly.h"

#include "stereocell/core/error.h"
#include "stereocell/core/options.h"
#include "stereocell/core/progress.h"
#include "stereocell/cubes/repair.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <limits>
#include <memory>
#include <queue>
#include <string>
#include <tuple>
#include <unordered_map>

namespace stereocell::cubes {

bool AssemblyOptions::Check(std::string* error) const {
  if (release_interval < 1) {
    return ViolatedConstraint(error,
                              "AssemblyOptions",
                              "release_interval",
                              release_interval,
                              "release_interval >= 1 (steps)");
  }
  if (build_rule.max_overhang < -1) {
    return ViolatedConstraint(error,
                              "AssemblyOptions",
                              "build_rule.max_overhang",
                              build_rule.max_overhang,
                              "max_overhang >= -1 (-1 = any lateral chain)");
  }
  if (final_rule.max_overhang < -1) {
    return ViolatedConstraint(error,
                              "AssemblyOptions",
                              "final_rule.max_overhang",
                              final_rule.max_overhang,
                              "max_overhang >= -1 (-1 = any lateral chain)");
  }
  return true;
}

namespace {

std::string Name(const Cell& c) {
  return "[" + std::to_string(c[0]) + ", " + std::to_string(c[1]) + ", " +
         std::to_string(c[2]) + "]";
}

int Axis(int direction) { return direction / 2; }

// Calls f(q, via) for every sliding-cube move from p in `g` (via: the cell
// a corner turn passes through; p itself for a slide).
template <typename F>
void ForEachMove(const CellGrid& g, const Cell& p, F&& f) {
  const auto& dirs = FaceDirections();
  auto free = [&](const Cell& c) {
    return c[2] >= 0 && g.Inside(c) && !g.Occupied(c);
  };
  for (int d = 0; d < 6; ++d) {
    const Cell q = p + dirs[d];
    if (!free(q)) continue;
    for (int n = 0; n < 6; ++n) {
      if (Axis(n) == Axis(d)) continue;
      if (g.Solid(p + dirs[n]) && g.Solid(q + dirs[n])) {
        f(q, p);
        break;
      }
    }
  }
  for (int a = 0; a < 6; ++a) {
    const Cell pivot = p + dirs[a];
    if (!g.Occupied(pivot)) continue;  // a cube; the table has no corner
    for (int b = 0; b < 6; ++b) {
      if (Axis(b) == Axis(a)) continue;
      const Cell via = p + dirs[b];
      const Cell q = pivot + dirs[b];
      if (free(via) && free(q)) f(q, via);
    }
  }
}

class Planner {
 public:
  Planner(CellGrid grid, const Cell& entry, const AssemblyOptions& o)
      : g_(std::move(grid)), entry_(entry), o_(o) {
    stamp_.assign(g_.Cells(), 0);
    score_.assign(g_.Cells(), 0);
    parent_.assign(g_.Cells(), 0);
  }
  CellGrid& grid() { return g_; }

  // A* from `from` to the entry over the sliding-cube moves; the cells
  // from `from` to the entry, or empty. The heuristic is the L1 distance
  // (a corner turn covers 2 of it in one step, so paths may be up to
  // twice the shortest; they stay legal).
  std::vector<Cell> PathToEntry(const Cell& from) {
    ++epoch_;
    using Item = std::tuple<int, int, std::size_t>;  // f, -g, cell
    std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
    auto h = [&](const Cell& c) {
      return std::abs(c[0] - entry_[0]) + std::abs(c[1] - entry_[1]) +
             std::abs(c[2] - entry_[2]);
    };
    const std::size_t start = g_.Index(from);
    const std::size_t goal = g_.Index(entry_);
    stamp_[start] = epoch_;
    score_[start] = 0;
    parent_[start] = start;
    open.emplace(h(from), 0, start);
    while (!open.empty()) {
      const int minus_g = std::get<1>(open.top());
      const std::size_t at = std::get<2>(open.top());
      open.pop();
      if (-minus_g > score_[at]) continue;
      if (at == goal) {
        std::vector<Cell> path;
        for (std::size_t c = goal;; c = parent_[c]) {
          path.push_back(g_.CellOf(c));
          if (c == start) break;
        }
        std::reverse(path.begin(), path.end());
        return path;
      }
      const int next = score_[at] + 1;
      ForEachMove(g_, g_.CellOf(at), [&](const Cell& q, const Cell&) {
        const std::size_t qi = g_.Index(q);
        if (stamp_[qi] == epoch_ && score_[qi] <= next) return;
        stamp_[qi] = epoch_;
        score_[qi] = next;
        parent_[qi] = at;
        open.emplace(next + h(q), -next, qi);
      });
    }
    return {};
  }

  // With `c` already cleared: whether every cube whose support could have
  // gone with it (its layer neighbours and the cube above) is still held
  // by `rule`.
  bool StillStands(const Cell& c, const SupportRule& rule) {
    const auto& dirs = FaceDirections();
    for (int d : {0, 1, 2, 3, 5}) {
      const Cell n = c + dirs[d];
      if (!g_.Occupied(n) || Grounded(g_, n)) continue;
      if (!LayerPartHeld(n, rule)) return false;
    }
    return true;
  }

 private:
  // The layer part (lateral neighbours in layer k) of `seed`, searched
  // from its grounded cubes.
  bool LayerPartHeld(const Cell& seed, const SupportRule& rule) {
    ++epoch_;
    part_.clear();
    part_.push_back(seed);
    stamp_[g_.Index(seed)] = epoch_;
    const auto& dirs = FaceDirections();
    for (std::size_t n = 0; n < part_.size(); ++n) {
      for (int d = 0; d < kLateral; ++d) {
        const Cell q = part_[n] + dirs[d];
        if (!g_.Occupied(q) || stamp_[g_.Index(q)] == epoch_) continue;
        stamp_[g_.Index(q)] = epoch_;
        part_.push_back(q);
      }
    }
    if (rule.max_overhang < 0) {
      return std::any_of(part_.begin(), part_.end(), [&](const Cell& q) {
        return Grounded(g_, q);
      });
    }
    // Distances from the grounded cubes, in score_ (stamped epoch_ + 1).
    ++epoch_;
    std::vector<Cell> queue;
    for (const auto& q : part_) {
      if (Grounded(g_, q)) {
        stamp_[g_.Index(q)] = epoch_;
        score_[g_.Index(q)] = 0;
        queue.push_back(q);
      }
    }
    for (std::size_t n = 0; n < queue.size(); ++n) {
      const int d0 = score_[g_.Index(queue[n])];
      for (int d = 0; d < kLateral; ++d) {
        const Cell q = queue[n] + dirs[d];
        if (!g_.Occupied(q) || stamp_[g_.Index(q)] == epoch_) continue;
        stamp_[g_.Index(q)] = epoch_;
        score_[g_.Index(q)] = d0 + 1;
        queue.push_back(q);
      }
    }
    if (queue.size() != part_.size()) return false;
    for (const auto& q : queue) {
      if (!rule.Holds(score_[g_.Index(q)])) return false;
    }
    return true;
  }

  CellGrid g_;
  Cell entry_;
  AssemblyOptions o_;
  std::uint32_t epoch_ = 0;
  std::vector<std::uint32_t> stamp_;
  std::vector<int> score_;
  std::vector<std::size_t> parent_;
  std::vector<Cell> part_;
};

// A cube may be inserted where no axis has both opposite neighbours
// occupied (the table counts below the floor layer).
bool Insertable(const CellGrid& g, const Cell& c) {
  const auto& dirs = FaceDirections();
  for (std::size_t axis = 0; axis < 3; ++axis) {
    if (g.Solid(c + dirs[2 * axis]) && g.Solid(c + dirs[2 * axis + 1])) {
      return false;
    }
  }
  return true;
}

struct Removal {
  Cell cell;
  std::vector<Cell> path;  // cell .. entry
};

// Takes cubes away one at a time, highest first and, within a level,
// nearest the entry first; a cube that cannot go yet (something on it, a
// neighbour on each side, a cube it holds, no path) waits until a cube
// near it has gone, or until nothing else can go. `only` limits the
// removal to the flagged cells (the scaffold); `insertion` applies the
// insertion rule (a disassembly that is reversed into a build). When
// cubes are left, *unblock (if given) gets the scaffold that would let the
// disassembly go on.
std::vector<Removal> Disassemble(Planner* planner,
                                 const std::vector<Cell>& cells,
                                 const Cell& entry,
                                 const SupportRule& rule,
                                 bool insertion,
                                 Progress* progress,
                                 std::vector<Cell>* unblock) {
  CellGrid& g = planner->grid();
  using Key = std::tuple<int, int, std::size_t>;
  std::priority_queue<Key, std::vector<Key>, std::greater<>> queue;
  std::vector<char> wanted(g.Cells(), 0);
  std::vector<char> waiting(g.Cells(), 0);
  std::vector<std::size_t> waiting_list;
  auto push = [&](const Cell& c) {
    if (!g.Inside(c)) return;  // below the floor layer (found by ASan)
    const std::size_t at = g.Index(c);
    if (!wanted[at] || !g.Occupied(c)) return;
    queue.emplace(
        -c[2], std::abs(c[0] - entry[0]) + std::abs(c[1] - entry[1]), at);
  };
  for (const auto& c : cells) wanted[g.Index(c)] = 1;
  const std::vector<char> member = wanted;
  for (const auto& c : cells) push(c);
  std::vector<Removal> out;
  bool progressed = false;
  const Cell up(0, 0, 1);
  while (out.size() < cells.size()) {
    if (queue.empty()) {
      if (waiting_list.empty() || !progressed) break;
      for (std::size_t at : waiting_list) {
        waiting[at] = 0;
        push(g.CellOf(at));
      }
      waiting_list.clear();
      progressed = false;
      continue;
    }
    const std::size_t at = std::get<2>(queue.top());
    queue.pop();
    const Cell c = g.CellOf(at);
    if (!wanted[at] || !g.Occupied(c) || waiting[at]) continue;
    auto wait = [&] {
      waiting[at] = 1;
      waiting_list.push_back(at);
    };
    if (insertion && (g.Occupied(c + up) || !Insertable(g, c))) {
      if (!g.Occupied(c + up)) wait();  // pushed again when its top goes
      continue;
    }
    g.Set(c, false);
    if (!planner->StillStands(c, rule)) {
      g.Set(c, true);
      wait();
      continue;
    }
    std::vector<Cell> path = planner->PathToEntry(c);
    if (path.empty()) {
      g.Set(c, true);
      wait();
      continue;
    }
    wanted[at] = 0;
    out.push_back({c, std::move(path)});
    progressed = true;
    if (progress != nullptr) progress->Step();
    // What may go now: the cube below, and the waiting cubes near.
    push(c - up);
    for (int k = -2; k <= 2; ++k) {
      for (int j = -2; j <= 2; ++j) {
        for (int i = -2; i <= 2; ++i) {
          const Cell q = c + Cell(i, j, k);
          if (!g.Inside(q) || !waiting[g.Index(q)]) continue;
          waiting[g.Index(q)] = 0;
          push(q);
        }
      }
    }
    waiting_list.erase(
        std::remove_if(waiting_list.begin(),
                       waiting_list.end(),
                       [&](std::size_t w) { return !waiting[w]; }),
        waiting_list.end());
  }
  if (unblock != nullptr && out.size() < cells.size()) {
    // Stuck: at the highest level where a cube could go but for the cubes
    // it holds, columns under those cubes (the caller adds them to the
    // scaffold and plans again). A straight span between two supports is
    // the usual case: its middle cannot be inserted last (two opposite
    // neighbours) and its ends hold the rest, so it must be built from
    // one end, over scaffold.
    int level = -1;
    std::vector<Cell> columns;
    for (const auto& c : cells) {
      if (!wanted[g.Index(c)] || g.Occupied(c + up) || !Insertable(g, c)) {
        continue;
      }
      g.Set(c, false);
      if (!planner->StillStands(c, rule) && c[2] >= level) {
        if (c[2] > level) columns.clear();
        level = c[2];
        for (int d = 0; d < kLateral; ++d) {
          const Cell n = c + FaceDirections()[d];
          if (!g.Occupied(n) || Grounded(g, n)) continue;
          // Down to the table or a cube of the whole structure (not of
          // what is left of it).
          for (Cell q = n - up; q[2] >= 0 && !member[g.Index(q)]; q -= up) {
            columns.push_back(q);
          }
        }
      }
      g.Set(c, true);
    }
    std::sort(columns.begin(), columns.end(), [](const Cell& a, const Cell& b) {
      return std::tie(a[2], a[1], a[0]) < std::tie(b[2], b[1], b[0]);
    });
    columns.erase(std::unique(columns.begin(), columns.end()), columns.end());
    *unblock = columns;
  }
  return out;
}

// Start steps for the trips, in order: trip n enters no earlier than
// n * release_interval, placements end in order (so the structure at any
// step is a prefix of the order), no two cubes share a cell or swap cells
// at any step, and every move leans only on cubes already placed. The
// placed prefix is rebuilt here, so that each move's supports are known.
void Schedule(CellGrid grid,
              const std::vector<Cell>& scaffold_and_model,
              std::vector<CubeTrip>* trips,
              int release_interval) {
  for (const auto& c : scaffold_and_model) grid.Set(c, false);
  std::vector<int> placed_at(grid.Cells(), -1);
  std::unordered_map<std::uint64_t, int> reserved;
  reserved.reserve(1 << 16);
  auto key = [&](const Cell& c, int t) {
    return (static_cast<std::uint64_t>(grid.Index(c)) << 32) |
           static_cast<std::uint32_t>(t);
  };
  auto owner = [&](const Cell& c, int t) {
    const auto it = reserved.find(key(c, t));
    return it == reserved.end() ? -1 : it->second;
  };
  const auto& dirs = FaceDirections();
  // The last step at which a move leans on each cell: a scaffold cube
  // leaves only after that.
  std::vector<int> leaned_until(grid.Cells(), -1);
  int last_end = -1, placements_end = -1, last_removal_start = -1;
  for (std::size_t n = 0; n < trips->size(); ++n) {
    CubeTrip& trip = (*trips)[n];
    const auto& path = trip.path;
    const int len = static_cast<int>(path.size());
    int lower = 0;
    if (!trip.removal) {
      lower =
          std::max(static_cast<int>(n) * release_interval, last_end + 2 - len);
    } else {
      // Scaffold leaves once the structure is complete, in the planned
      // order, one cube every release interval, and never from under a
      // cube still leaning on it.
      lower = std::max({placements_end + 1,
                        last_removal_start + release_interval,
                        leaned_until[grid.Index(path.front())] + 1});
      grid.Set(path.front(), false);
    }
    // What each move leans on, and the cell a corner turn passes.
    std::vector<Cell> via(path.size(), Cell(0, 0, -1));
    std::vector<std::array<Cell, 2>> leans(path.size(),
                                           {Cell(0, 0, -1), Cell(0, 0, -1)});
    for (int t = 0; t + 1 < len; ++t) {
      const Cell& p = path[t];
      const Cell& q = path[t + 1];
      int lean = std::numeric_limits<int>::max();
      auto consider = [&](std::initializer_list<Cell> cells) {
        int latest = -1;
        for (const auto& c : cells) {
          if (c[2] < 0) continue;
          if (!grid.Occupied(c)) return;
          latest = std::max(latest, placed_at[grid.Index(c)]);
        }
        if (latest < lean) {
          lean = latest;
          int k = 0;
          leans[t] = {Cell(0, 0, -1), Cell(0, 0, -1)};
          for (const auto& c : cells) leans[t][k++] = c;
        }
      };
      const Cell d = q - p;
      if (std::abs(d[0]) + std::abs(d[1]) + std::abs(d[2]) == 1) {
        for (int m = 0; m < 6; ++m) {
          if (dirs[m].dot(d) != 0) continue;
          consider({p + dirs[m], q + dirs[m]});
        }
      } else {
        for (int m = 0; m < 6; ++m) {
          const Cell& a = dirs[m];
          if (a.dot(d) != 1) continue;
          const Cell b = d - a;
          if (grid.Occupied(p + a) && !grid.Occupied(p + b)) {
            consider({p + a});
            via[t] = p + b;
          }
        }
      }
      if (lean != std::numeric_limits<int>::max()) {
        lower = std::max(lower, lean - t);
      }
    }
    auto clash = [&](int s) {
      for (int t = 0; t < len; ++t) {
        const int o = owner(path[t], s + t);
        if (o >= 0) return true;
        if (t > 0) {
          const int a = owner(path[t], s + t - 1);
          if (a >= 0 && a == owner(path[t - 1], s + t)) return true;
        }
        if (via[t][2] >= 0 &&
            (owner(via[t], s + t) >= 0 || owner(via[t], s + t + 1) >= 0)) {
          return true;
        }
      }
      return false;
    };
    int s = lower;
    while (clash(s)) ++s;
    trip.start = s;
    for (int t = 0; t < len; ++t) {
      for (const auto& c : leans[t]) {
        if (c[2] < 0) continue;
        int& until = leaned_until[grid.Index(c)];
        until = std::max(until, s + t);
      }
      reserved[key(path[t], s + t)] = static_cast<int>(n);
      if (via[t][2] >= 0) {
        reserved.emplace(key(via[t], s + t), static_cast<int>(n));
        reserved.emplace(key(via[t], s + t + 1), static_cast<int>(n));
      }
    }
    last_end = trip.End();
    if (!trip.removal) {
      grid.Set(path.back(), true);
      placed_at[grid.Index(path.back())] = last_end;
      placements_end = last_end;
    } else {
      last_removal_start = s;
    }
  }
}

}  // namespace

AssemblyPlan PlanAssembly(const CubeModel& model, const AssemblyOptions& o) {
  CheckOptionsOrThrow(o);
  const auto t0 = std::chrono::steady_clock::now();
  AssemblyPlan plan;
  plan.stats.total = static_cast<int>(model.cubes.size());
  if (model.cubes.empty()) return plan;
  std::string why;
  if (!IsBuildable(model, o.final_rule, &why)) {
    throw InvalidInput("the cube model cannot be built as it is (" + why +
                       "): repair it first ('stereocell cubes' repairs by "
                       "default)");
  }
  plan.scaffold = SupportColumns(model, o.build_rule);
  Cell lo = model.cubes[0], hi = model.cubes[0];
  for (const auto& c : model.cubes) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], c[a]);
      hi[a] = std::max(hi[a], c[a]);
    }
  }
  plan.entry = o.entry_given ? Cell(o.entry[0], o.entry[1], 0)
                             : Cell((lo[0] + hi[0]) / 2, lo[1] - 1, 0);
  if (std::find(model.cubes.begin(), model.cubes.end(), plan.entry) !=
      model.cubes.end()) {
    throw InvalidInput("the entry cell " + Name(plan.entry) +
                       " lies in the model");
  }
  // Plans until the disassembly goes through, adding the scaffold it asks
  // for each time it is stuck (the scaffold only grows, so this ends).
  std::vector<Cell> all;
  CellGrid grid;
  std::vector<Removal> build;
  std::unique_ptr<Planner> planner;
  constexpr int kMaxAttempts = 100;
  for (int attempt = 0;; ++attempt) {
    all = model.cubes;
    all.insert(all.end(), plan.scaffold.begin(), plan.scaffold.end());
    // Room to move around the structure: two cells on every side and
    // over the top, and the entry.
    std::vector<Cell> box = all;
    box.push_back(plan.entry);
    grid = GridAround(box, 2, 1);
    grid.Set(plan.entry, false);
    planner = std::make_unique<Planner>(grid, plan.entry, o);
    std::vector<Cell> more;
    {
      Progress progress(attempt == 0 ? "planning the assembly"
                                     : "planning the assembly again, with "
                                       "more scaffold",
                        all.size(),
                        o.quiet);
      build = Disassemble(
          planner.get(), all, plan.entry, o.build_rule, true, &progress, &more);
      progress.Done();
    }
    if (build.size() == all.size()) break;
    if (std::find(more.begin(), more.end(), plan.entry) != more.end()) {
      throw InvalidInput("the entry cell " + Name(plan.entry) +
                         " lies under the model, where scaffold must stand");
    }
    if (more.empty() || attempt == kMaxAttempts) {
      Cell stuck = plan.entry;
      for (const auto& c : all) {
        if (planner->grid().Occupied(c)) stuck = c;
      }
      throw NotConverged("no assembly order found: " +
                         std::to_string(all.size() - build.size()) +
                         " cubes cannot be ordered, among them " + Name(stuck));
    }
    plan.scaffold.insert(plan.scaffold.end(), more.begin(), more.end());
  }
  std::vector<char> is_scaffold(grid.Cells(), 0);
  for (const auto& c : plan.scaffold) is_scaffold[grid.Index(c)] = 1;

  // The build is the disassembly reversed; the planner's grid is now
  // empty, so the scaffold is taken away from the finished structure.
  for (auto it = build.rbegin(); it != build.rend(); ++it) {
    CubeTrip trip;
    trip.target = it->cell;
    trip.scaffold = is_scaffold[grid.Index(it->cell)] != 0;
    trip.path.assign(it->path.rbegin(), it->path.rend());
    plan.trips.push_back(std::move(trip));
  }
  for (const auto& c : all) planner->grid().Set(c, true);
  const std::vector<Removal> removals = Disassemble(planner.get(),
                                                    plan.scaffold,
                                                    plan.entry,
                                                    o.final_rule,
                                                    false,
                                                    nullptr,
                                                    nullptr);
  for (const auto& r : removals) {
    CubeTrip trip;
    trip.target = r.cell;
    trip.scaffold = true;
    trip.removal = true;
    trip.path = r.path;
    plan.trips.push_back(std::move(trip));
  }
  Schedule(grid, all, &plan.trips, o.release_interval);

  AssemblyStats& s = plan.stats;
  s.scaffold = static_cast<int>(plan.scaffold.size());
  s.scaffold_left = s.scaffold - static_cast<int>(removals.size());
  std::vector<std::pair<int, int>> events;
  for (const auto& trip : plan.trips) {
    if (!trip.removal && !trip.scaffold) ++s.placed;
    s.moves += static_cast<long long>(trip.path.size()) - 1;
    s.makespan_steps = std::max(s.makespan_steps, trip.End());
    events.emplace_back(trip.start, 1);
    events.emplace_back(trip.End(), -1);
  }
  std::sort(events.begin(), events.end());
  int moving = 0;
  for (const auto& e : events) {
    moving += e.second;
    s.max_moving = std::max(s.max_moving, moving);
  }
  s.plan_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  return plan;
}

nlohmann::json AssemblyPlanJson(const CubeModel& model,
                                const AssemblyPlan& plan) {
  auto cell = [](const Cell& c) {
    return nlohmann::json::array({c[0], c[1], c[2]});
  };
  auto cells = [&](const std::vector<Cell>& v) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& c : v) a.push_back(cell(c));
    return a;
  };
  nlohmann::json order = nlohmann::json::array();
  nlohmann::json paths = nlohmann::json::array();
  nlohmann::json timeline = nlohmann::json::array();
  nlohmann::json kinds = nlohmann::json::array();
  nlohmann::json removals = nlohmann::json::array();
  for (const auto& t : plan.trips) {
    if (t.removal) {
      removals.push_back({{"cell", cell(t.target)},
                          {"path", cells(t.path)},
                          {"start", t.start},
                          {"end", t.End()}});
      continue;
    }
    order.push_back(cell(t.target));
    paths.push_back(cells(t.path));
    timeline.push_back({t.start, t.End()});
    kinds.push_back(t.scaffold ? "scaffold" : "model");
  }
  return {{"cube_mm", model.cube_mm},
          {"origin_mm", {model.origin_mm[0], model.origin_mm[1], 0.0}},
          {"entry", cell(plan.entry)},
          {"order", order},
          {"kind", kinds},
          {"paths", paths},
          {"timeline", timeline},
          {"scaffold", cells(plan.scaffold)},
          {"removals", removals},
          {"stats", AssemblyStatsJson(plan.stats)}};
}

nlohmann::json AssemblyStatsJson(const AssemblyStats& s) {
  return {{"placed", s.placed},
          {"total", s.total},
          {"scaffold", s.scaffold},
          {"scaffold_left", s.scaffold_left},
          {"moves", s.moves},
          {"makespan_steps", s.makespan_steps},
          {"max_moving", s.max_moving},
          {"plan_s", s.plan_s}};
}

AssemblyPlan AssemblyPlanFromJson(const nlohmann::json& j,
                                  const std::string& name) {
  AssemblyPlan plan;
  auto cell = [](const nlohmann::json& c) {
    if (c.size() != 3) throw InvalidInput("a cell is not [i, j, k]");
    return Cell(c.at(0).get<int>(), c.at(1).get<int>(), c.at(2).get<int>());
  };
  auto cells = [&](const nlohmann::json& a) {
    std::vector<Cell> v;
    for (const auto& c : a) v.push_back(cell(c));
    return v;
  };
  try {
    plan.entry = cell(j.at("entry"));
    const auto& order = j.at("order");
    const auto& paths = j.at("paths");
    const auto& timeline = j.at("timeline");
    const auto& kinds = j.at("kind");
    if (paths.size() != order.size() || timeline.size() != order.size() ||
        kinds.size() != order.size()) {
      throw InvalidInput("order, kind, paths and timeline differ in length");
    }
    for (std::size_t n = 0; n < order.size(); ++n) {
      CubeTrip t;
      t.target = cell(order[n]);
      t.scaffold = kinds[n].get<std::string>() == "scaffold";
      t.path = cells(paths[n]);
      t.start = timeline[n].at(0).get<int>();
      if (t.path.empty() || t.End() != timeline[n].at(1).get<int>()) {
        throw InvalidInput("trip " + std::to_string(n) +
                           ": its path does not span its timeline");
      }
      plan.trips.push_back(std::move(t));
    }
    plan.scaffold = cells(j.at("scaffold"));
    for (const auto& r : j.at("removals")) {
      CubeTrip t;
      t.target = cell(r.at("cell"));
      t.scaffold = true;
      t.removal = true;
      t.path = cells(r.at("path"));
      t.start = r.at("start").get<int>();
      if (t.path.empty()) throw InvalidInput("a removal has no path");
      plan.trips.push_back(std::move(t));
    }
    const auto& s = j.at("stats");
    plan.stats.placed = s.at("placed").get<int>();
    plan.stats.total = s.at("total").get<int>();
    plan.stats.scaffold = s.at("scaffold").get<int>();
    plan.stats.scaffold_left = s.at("scaffold_left").get<int>();
    plan.stats.moves = s.at("moves").get<long long>();
    plan.stats.makespan_steps = s.at("makespan_steps").get<int>();
    plan.stats.max_moving = s.at("max_moving").get<int>();
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInput("'" + name + "': not an assembly plan (" + e.what() +
                       ")");
  } catch (const InvalidInput& e) {
    throw InvalidInput("'" + name + "': " + e.what());
  }
  return plan;
}

}  // namespace stereocell::cubes
