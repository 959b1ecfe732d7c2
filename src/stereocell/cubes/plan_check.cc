#include "stereocell/cubes/plan_check.h"

// GCC 12 warns falsely on chains of std::string operator+ here (GCC bug
// 105651, -Wrestrict inside char_traits).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wrestrict"
#endif

#include <algorithm>
#include <cstdint>
#include <deque>
#include <map>
#include <unordered_map>
#include <unordered_set>

namespace stereocell::cubes {
namespace {

using Key = std::int64_t;

Key Pack(const Cell& c) {
  return ((static_cast<Key>(c[0]) + (1 << 20)) << 42) |
         ((static_cast<Key>(c[1]) + (1 << 20)) << 21) |
         (static_cast<Key>(c[2]) + (1 << 20));
}

std::string Name(const Cell& c) {
  return "[" + std::to_string(c[0]) + ", " + std::to_string(c[1]) + ", " +
         std::to_string(c[2]) + "]";
}

const Cell kUnit[6] = {
    {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};

struct Structure {
  std::unordered_set<Key> cells;
  bool Has(const Cell& c) const { return cells.count(Pack(c)) != 0; }
  bool Solid(const Cell& c) const { return c[2] < 0 || Has(c); }

  // Whether `c` (placed) is held: on the table, on a cube, or within the
  // rule's reach of such a cube through its layer.
  bool Held(const Cell& c, const SupportRule& rule) const {
    if (Solid(c - Cell(0, 0, 1))) return true;
    std::unordered_map<Key, int> seen{{Pack(c), 0}};
    std::deque<Cell> queue{c};
    while (!queue.empty()) {
      const Cell p = queue.front();
      queue.pop_front();
      const int d = seen[Pack(p)];
      for (int u = 0; u < 4; ++u) {
        const Cell q = p + kUnit[u];
        if (!Has(q) || seen.count(Pack(q))) continue;
        if (Solid(q - Cell(0, 0, 1))) return rule.Holds(d + 1);
        seen[Pack(q)] = d + 1;
        queue.push_back(q);
      }
    }
    return false;
  }

  // Whether every cube reaches the table through placed cubes.
  bool AllReachTable(Cell* lost) const {
    std::unordered_set<Key> reached;
    std::deque<Cell> queue;
    std::vector<Cell> all;
    for (Key k : cells) {
      const Cell c(static_cast<int>((k >> 42) - (1 << 20)),
                   static_cast<int>(((k >> 21) & ((1 << 21) - 1)) - (1 << 20)),
                   static_cast<int>((k & ((1 << 21) - 1)) - (1 << 20)));
      all.push_back(c);
      if (c[2] == 0) {
        reached.insert(k);
        queue.push_back(c);
      }
    }
    while (!queue.empty()) {
      const Cell p = queue.front();
      queue.pop_front();
      for (const auto& u : kUnit) {
        const Cell q = p + u;
        if (Has(q) && reached.insert(Pack(q)).second) queue.push_back(q);
      }
    }
    for (const auto& c : all) {
      if (!reached.count(Pack(c))) {
        *lost = c;
        return false;
      }
    }
    return true;
  }
};

// The cell a corner turn from p to q passes through, or why it is no move.
bool LegalMove(const Structure& s, const Cell& p, const Cell& q, Cell* via) {
  const Cell d = q - p;
  const int l1 = std::abs(d[0]) + std::abs(d[1]) + std::abs(d[2]);
  if (q[2] < 0 || s.Has(q)) return false;
  if (l1 == 1) {
    *via = Cell(0, 0, -1);
    for (const auto& n : kUnit) {
      if (n.dot(d) != 0) continue;
      if (s.Solid(p + n) && s.Solid(q + n)) return true;
    }
    return false;
  }
  if (l1 != 2 || std::abs(d[0]) > 1 || std::abs(d[1]) > 1 ||
      std::abs(d[2]) > 1) {
    return false;
  }
  for (const auto& a : kUnit) {
    if (a.dot(d) != 1) continue;
    const Cell b = d - a;
    // Around a placed cube at p + a, through p + b.
    if (s.Has(p + a) && (p + a)[2] >= 0 && !s.Has(p + b) && (p + b)[2] >= 0) {
      *via = p + b;
      return true;
    }
  }
  return false;
}

}  // namespace

std::string CheckAssemblyPlan(const CubeModel& model,
                              const AssemblyPlan& plan,
                              const AssemblyOptions& rules) {
  std::unordered_set<Key> scaffold;
  for (const auto& c : plan.scaffold) scaffold.insert(Pack(c));
  int makespan = 0;
  std::map<int, std::vector<int>> starting;
  int placement = 0;
  for (std::size_t n = 0; n < plan.trips.size(); ++n) {
    const CubeTrip& t = plan.trips[n];
    const std::string who = "trip " + std::to_string(n);
    if (t.path.empty()) return who + ": no path";
    if (!t.removal) {
      if (t.path.front() != plan.entry) {
        return who + ": does not start at the entry";
      }
      if (t.path.back() != t.target) return who + ": does not end at its cube";
      if (t.start < placement * rules.release_interval) {
        return who + ": starts before its release";
      }
      ++placement;
    } else {
      if (t.path.front() != t.target || t.path.back() != plan.entry) {
        return who + ": a removal must go from its cube to the entry";
      }
    }
    if (t.scaffold != (scaffold.count(Pack(t.target)) != 0)) {
      return who + ": its scaffold flag disagrees with the scaffold list";
    }
    starting[t.start].push_back(static_cast<int>(n));
    makespan = std::max(makespan, t.End());
  }

  Structure s;
  std::vector<int> active;
  for (int time = 0; time <= makespan; ++time) {
    const std::string at = "step " + std::to_string(time) + ": ";
    // Removals set out: their cube leaves the structure.
    if (starting.count(time)) {
      for (int n : starting[time]) {
        const CubeTrip& t = plan.trips[n];
        active.push_back(n);
        if (!t.removal) continue;
        if (!s.Has(t.target)) {
          return at + "trip " + std::to_string(n) + " removes " +
                 Name(t.target) + ", which is not placed";
        }
        s.cells.erase(Pack(t.target));
        for (const auto& u : kUnit) {
          const Cell q = t.target + u;
          if (s.Has(q) && !s.Held(q, rules.final_rule)) {
            return at + "taking " + Name(t.target) + " away leaves " + Name(q) +
                   " unheld";
          }
        }
        Cell lost;
        if (!s.AllReachTable(&lost)) {
          return at + "taking " + Name(t.target) + " away cuts " + Name(lost) +
                 " off the table";
        }
      }
    }
    std::unordered_map<Key, int> here, next;
    auto where = [&](int n, int when) {
      const CubeTrip& t = plan.trips[n];
      return t.path[std::min<int>(when - t.start,
                                  static_cast<int>(t.path.size()) - 1)];
    };
    for (int n : active) {
      const Cell p = where(n, time);
      if (p[2] < 0)
        return at + "trip " + std::to_string(n) + " below the table";
      if (s.Has(p)) {
        return at + "trip " + std::to_string(n) + " is inside placed cube " +
               Name(p);
      }
      if (!here.emplace(Pack(p), n).second) {
        return at + "trips " + std::to_string(here[Pack(p)]) + " and " +
               std::to_string(n) + " share " + Name(p);
      }
      if (time < plan.trips[n].End()) next[Pack(where(n, time + 1))] = n;
    }
    // Arrivals: placed now, if the rules allow it.
    std::vector<int> still;
    for (int n : active) {
      const CubeTrip& t = plan.trips[n];
      if (time < t.End()) {
        still.push_back(n);
        continue;
      }
      if (t.removal) continue;  // back at the entry: it leaves
      const Cell c = t.target;
      for (std::size_t axis = 0; axis < 3; ++axis) {
        if (s.Solid(c + kUnit[2 * axis]) && s.Solid(c + kUnit[2 * axis + 1])) {
          return at + "cube " + Name(c) +
                 " is inserted between two occupied opposite neighbours";
        }
      }
      s.cells.insert(Pack(c));
      if (!s.Held(c, rules.build_rule)) {
        return at + "cube " + Name(c) + " floats (not held by the build rule)";
      }
      bool touches = c[2] == 0;
      for (const auto& u : kUnit) touches = touches || s.Has(c + u);
      if (!touches) {
        return at + "cube " + Name(c) + " does not touch the structure";
      }
      here.erase(Pack(c));
    }
    active = still;
    // Moves to the next step.
    for (int n : active) {
      const Cell p = where(n, time);
      const Cell q = where(n, time + 1);
      const std::string who = "trip " + std::to_string(n);
      Cell via;
      if (!LegalMove(s, p, q, &via)) {
        return at + who + " moves " + Name(p) + " -> " + Name(q) +
               ": not a sliding-cube move on the structure as it stands";
      }
      const auto back = here.find(Pack(q));
      if (back != here.end() && back->second != n && next.count(Pack(p)) &&
          next[Pack(p)] == back->second) {
        return at + who + " swaps cells with trip " +
               std::to_string(back->second);
      }
      if (via[2] >= 0) {
        for (const auto* m : {&here, &next}) {
          const auto it = m->find(Pack(via));
          if (it != m->end() && it->second != n) {
            return at + who + " turns a corner through " + Name(via) +
                   ", where trip " + std::to_string(it->second) + " is";
          }
        }
      }
    }
  }
  std::unordered_set<Key> want;
  for (const auto& c : model.cubes) want.insert(Pack(c));
  for (Key k : s.cells) {
    if (!want.count(k)) {
      return scaffold.count(k) ? "a scaffold cube is left at the end"
                               : "a cube not in the model is placed";
    }
  }
  if (s.cells.size() != want.size()) {
    return std::to_string(want.size() - s.cells.size()) +
           " model cubes are never placed";
  }
  return "";
}

}  // namespace stereocell::cubes
