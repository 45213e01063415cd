#include "stages/regions/regions.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <set>
#include <sstream>
#include <stdexcept>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/convex_hull_2.h>

#include "common/error.h"
#include "common/format.h"
#include "schemas/embedding.h"
#include "stages/regions/grid_geometry.h"
#include "stages/regions/region_polygons.h"

namespace demoplan {

const std::vector<std::string>& WaypointPolicyNames() {
  static const std::vector<std::string> names{"centre", "nearest", "compromise"};
  return names;
}

bool RegionsOptions::Check(std::string* error) const {
  return RegionsParams().Check(*this, error);
}

const ParamTable<RegionsOptions>& RegionsParams() {
  static const ParamTable<RegionsOptions> table =
      ParamTable<RegionsOptions>("regions")
          .Choice("planning.embedding", &RegionsOptions::embedding, PlanningEmbeddingChoices(),
                  kPlanningEmbeddingMeaning)
          .Choice("waypoint", &RegionsOptions::waypoint, WaypointPolicyNames(),
                  "the point of a region's exit boundary its control law aims at: the centre "
                  "(safest), the nearest visible point (shortest), or a compromise that "
                  "favours the centre at narrow boundaries")
          .Double("compromise_width", &RegionsOptions::compromise_width, 0.0, 1e9,
                  "boundary width (planning units) at which the compromise weighs centre and "
                  "nearest point equally; 0: ten grid cells")
          .Double("goal_margin", &RegionsOptions::goal_margin, 0.0, 1e9,
                  "the goal region holds the safe cells within this distance (planning units) "
                  "of the convex hull of the demonstrations' end points; 0: two grid cells")
          .Double("band_cells", &RegionsOptions::band_cells, 1.5, 1000.0,
                  "width of one step of the planning frontier, in grid cells")
          .Int("min_branch_cells", &RegionsOptions::min_branch_cells, 1, 1000000,
               "a frontier piece with fewer cells does not split a region around a hole")
          .Int("min_hole_cells", &RegionsOptions::min_hole_cells, 0, 1000000,
               "unsafe islands of fewer cells do not split the frontier (they still block "
               "lines of sight); 0: every island does")
          .Double("merge_fraction", &RegionsOptions::merge_fraction, 0.0, 1.0,
                  "regions with fewer cells than this fraction of the safe area are merged "
                  "into a neighbour where every cell still sees the merged region's exit; "
                  "0: keep every region the sweep formed");
  return table;
}

WaypointPolicy ParseWaypointPolicy(const std::string& name) {
  const auto& names = WaypointPolicyNames();
  const auto it = std::find(names.begin(), names.end(), name);
  if (it != names.end()) return static_cast<WaypointPolicy>(it - names.begin());
  std::string allowed;
  for (const auto& n : names) allowed += (allowed.empty() ? "" : ", ") + n;
  throw InputError("regions.waypoint", "'" + name + "' is not a waypoint policy (" + allowed + ")");
}

namespace {

constexpr std::int32_t kUnassigned = -3;

// 12345 -> "12,345".

// Distance from p to the convex polygon `hull` (counter-clockwise; 1 or 2
// points degenerate to a point or a segment); 0 inside.
double DistanceToHull(const std::vector<Eigen::Vector2d>& hull, const Eigen::Vector2d& p) {
  const auto segment_distance = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                   const Eigen::Vector2d& q) {
    const Eigen::Vector2d ab = b - a;
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0 ? std::clamp((q - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    return (a + t * ab - q).norm();
  };
  if (hull.size() == 1) return (hull[0] - p).norm();
  bool inside = hull.size() >= 3;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector2d& a = hull[i];
    const Eigen::Vector2d& b = hull[(i + 1) % hull.size()];
    const Eigen::Vector2d ab = b - a, ap = p - a;
    if (ab.x() * ap.y() - ab.y() * ap.x() < 0) inside = false;
    best = std::min(best, segment_distance(a, b, p));
  }
  return inside ? 0.0 : best;
}

struct GoalRegion {
  std::vector<int> cells;
  std::string construction;
};

// The goal (the paper: "the region containing the endpoints of all example
// trajectories"): the safe cells within `margin` of the convex hull of the
// end points, kept where they connect, inside that set, to an end point's
// cell. An end point in an unsafe cell stands in the nearest safe cell
// instead, if one lies within `reach`: end points often coincide at a tip
// of the embedding thinner than a cell, whose cell centres fall outside the
// lift triangulation.
GoalRegion BuildGoal(const SafeSet& safe_set, double margin, double reach, Reporter& reporter) {
  const PlanningGrid& grid = safe_set.grid;
  std::vector<int> safe_cells;
  for (int c = 0; c < grid.cells(); ++c) {
    if (safe_set.Safe(c)) safe_cells.push_back(c);
  }
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  std::vector<K::Point_2> ends, hull_points;
  std::vector<int> seeds;
  int moved = 0;
  double farthest_move = 0.0;
  for (int s = 0; s < safe_set.demos.demos(); ++s) {
    Eigen::Vector2d e = safe_set.demos.End(s);
    int c = grid.CellOf(e);
    if (c < 0 || !safe_set.Safe(c)) {
      int best = -1;
      double best_d = reach;
      for (int k : safe_cells) {
        const double d = (grid.Centre(k) - e).norm();
        if (d <= best_d) best = k, best_d = d;
      }
      if (best < 0) continue;
      c = best;
      e = grid.Centre(best);
      ++moved;
      farthest_move = std::max(farthest_move, best_d);
    }
    seeds.push_back(c);
    ends.emplace_back(e.x(), e.y());
  }
  if (seeds.empty()) {
    throw InputError("regions.goal_margin",
                     "no demonstration end point lies in or near the safe area (none within " +
                         std::to_string(reach) + " of a safe cell); widen regions.goal_margin "
                         "or the safe set (safeset.radius)");
  }
  CGAL::convex_hull_2(ends.begin(), ends.end(), std::back_inserter(hull_points));
  std::vector<Eigen::Vector2d> hull;
  for (const auto& p : hull_points) hull.emplace_back(p.x(), p.y());
  std::vector<std::uint8_t> candidate(grid.cells(), 0);
  for (int c : safe_cells) {
    if (DistanceToHull(hull, grid.Centre(c)) <= margin) candidate[c] = 1;
  }
  for (int c : seeds) candidate[c] = 1;
  std::vector<double> distance;
  std::vector<int> parent;
  GridDijkstra(grid, candidate, seeds, &distance, &parent);
  GoalRegion goal;
  for (int c = 0; c < grid.cells(); ++c) {
    if (std::isfinite(distance[c])) goal.cells.push_back(c);
  }
  std::ostringstream text;
  text << "safe cells within " << margin << " of the convex hull of the "
       << safe_set.demos.demos() << " demonstration end points (" << hull.size()
       << " hull vertices), connected to an end point";
  if (moved > 0) {
    text << "; " << moved << " end point(s) in unsafe cells replaced by the nearest safe cell (at most "
         << farthest_move << " away)";
    reporter.Warn(std::to_string(moved) + " demonstration end point(s) lie outside the safe area; "
                  "the goal uses the nearest safe cells, at most " + std::to_string(farthest_move) +
                  " away");
  }
  goal.construction = text.str();
  return goal;
}

// The region sweep's state.
class Sweep {
 public:
  Sweep(const SafeSet& safe_set, const RegionsOptions& options, const std::vector<double>& dist,
        const std::vector<int>& parent, std::vector<std::int32_t>* labels)
      : grid_(safe_set.grid),
        safe_(safe_set.safe),
        options_(options),
        dist_(dist),
        parent_(parent),
        labels_(*labels),
        witness_(grid_.cells(), -1),
        component_(grid_.cells(), -1) {
    FindSmallIslands();
  }

  // Region 0 is the goal; it has no exit.
  void AddGoal() {
    exits_.emplace_back();
    open_.push_back(false);
  }

  void Run(Reporter& reporter) {
    const double band = options_.band_cells * grid_.cell;
    std::vector<std::vector<int>> levels;
    for (int c = 0; c < grid_.cells(); ++c) {
      if (labels_[c] != kUnassigned) continue;
      const int level = static_cast<int>(std::floor(dist_[c] / band));
      if (level >= static_cast<int>(levels.size())) levels.resize(level + 1);
      levels[level].push_back(c);
    }
    std::vector<int> pending;
    for (std::size_t k = 0; k < levels.size() || !pending.empty(); ++k) {
      if (reporter.Cancelled()) throw Cancelled();
      if (k < levels.size()) pending.insert(pending.end(), levels[k].begin(), levels[k].end());
      if (pending.empty()) continue;
      pending = Step(pending);
      if (k % 8 == 0 && !levels.empty()) {
        reporter.Progress(std::min(1.0, static_cast<double>(k) / levels.size()),
                          "sweeping the planning frontier");
      }
      if (k > levels.size() + static_cast<std::size_t>(grid_.cells())) {
        throw std::logic_error("region sweep makes no progress");
      }
    }
  }

  const std::vector<std::vector<int>>& exits() const { return exits_; }
  long long visibility_tests() const { return tests_; }

 private:
  struct Piece {
    std::vector<int> cells;
    std::vector<int> adjacent;  // labelled neighbour cells
    std::set<int> parents;      // their regions
  };

  bool Free(int c) const { return safe_[c] != 0; }

  // One frontier step: splits the pending cells into connected pieces and
  // assigns each to a region; returns the cells deferred to the next step.
  std::vector<int> Step(const std::vector<int>& pending) {
    const std::vector<Piece> pieces = JoinedAcrossSmallIslands(FrontierPieces(pending));
    std::map<int, std::vector<int>> by_parent;  // open region -> its pieces
    std::vector<int> opening;                    // pieces that open new regions
    for (std::size_t i = 0; i < pieces.size(); ++i) {
      const Piece& p = pieces[i];
      if (p.parents.empty()) throw std::logic_error("frontier piece touches no region");
      const int r = *p.parents.begin();
      if (p.parents.size() == 1 && open_[r]) {
        by_parent[r].push_back(static_cast<int>(i));
      } else {
        opening.push_back(static_cast<int>(i));
      }
    }
    GrowOpenRegions(pieces, by_parent, &opening);
    // A piece that touches several regions joins the open one it borders
    // most of, if all its cells see that region's exit boundary; opening a
    // new region instead would cut a thin band each step where two regions
    // meet along the frontier.
    std::vector<int> still_opening;
    for (int i : opening) {
      const Piece& p = pieces[i];
      if (p.parents.size() >= 2 && JoinOpenParent(p)) continue;
      still_opening.push_back(i);
    }
    return OpenRegions(pieces, still_opening);
  }

  // The pending cells' connected pieces, each with the labelled cells it
  // touches and their regions, its cells nearest the goal first.
  std::vector<Piece> FrontierPieces(const std::vector<int>& pending) {
    std::vector<Piece> pieces;
    for (int c : pending) component_[c] = -2;
    for (int seed : pending) {
      if (component_[seed] != -2) continue;
      Piece piece;
      const int id = static_cast<int>(pieces.size());
      std::vector<int> stack{seed};
      component_[seed] = id;
      while (!stack.empty()) {
        const int c = stack.back();
        stack.pop_back();
        piece.cells.push_back(c);
        ForEachMove(grid_, c, [this](int n) { return Free(n); }, [&](int n, double) {
          if (component_[n] == -2) {
            component_[n] = id;
            stack.push_back(n);
          } else if (labels_[n] >= 0) {
            piece.adjacent.push_back(n);
            piece.parents.insert(labels_[n]);
          }
        });
      }
      std::sort(piece.adjacent.begin(), piece.adjacent.end());
      piece.adjacent.erase(std::unique(piece.adjacent.begin(), piece.adjacent.end()),
                           piece.adjacent.end());
      // Nearest the goal first, so that witnesses propagate outwards.
      std::sort(piece.cells.begin(), piece.cells.end(),
                [this](int a, int b) { return dist_[a] < dist_[b]; });
      pieces.push_back(std::move(piece));
    }
    for (int c : pending) component_[c] = -1;
    return pieces;
  }

  // Each open region takes its pieces whose cells all see its exit; a region
  // whose frontier splits around a hole, or that a piece cannot join, closes,
  // and those pieces go to `opening`.
  void GrowOpenRegions(const std::vector<Piece>& pieces,
                       const std::map<int, std::vector<int>>& by_parent, std::vector<int>* opening) {
    // Components of the unassigned cells, before this step assigns any.
    bool labelled = false;
    for (const auto& [r, ids] : by_parent) {
      if (!labelled && SignificantPieces(pieces, ids).size() >= 2) {
        LabelUnassigned();
        labelled = true;
      }
    }
    for (const auto& [r, ids] : by_parent) {
      if (labelled && AroundHole(pieces, ids)) {
        // The frontier splits around a hole: each part goes on as its own
        // region. (Pieces that part for good, at branches or in corners,
        // stay in the region while they see its exit.)
        open_[r] = false;
        opening->insert(opening->end(), ids.begin(), ids.end());
        continue;
      }
      bool failed = false;
      for (int i : ids) {
        if (AllSee(pieces[i].cells, r)) {
          for (int c : pieces[i].cells) labels_[c] = r;
        } else {
          failed = true;
          opening->push_back(i);
        }
      }
      if (failed) open_[r] = false;
    }
  }

  // A new region for each of the pieces, its exit the labelled cells the
  // piece touches; the cells that do not see that exit are returned.
  std::vector<int> OpenRegions(const std::vector<Piece>& pieces, const std::vector<int>& opening) {
    std::vector<int> deferred;
    for (int i : opening) {
      const Piece& p = pieces[i];
      const int r = static_cast<int>(exits_.size());
      exits_.push_back(p.adjacent);
      open_.push_back(true);
      int joined = 0;
      for (int c : p.cells) {
        if (Sees(c, r)) {
          labels_[c] = r;
          ++joined;
        } else {
          deferred.push_back(c);
        }
      }
      if (joined == 0) throw std::logic_error("a new region received no cell");
    }
    return deferred;
  }

  // Unsafe islands (8-connected unsafe cells not touching the grid's
  // border) of fewer than min_hole_cells cells: specks left by the
  // cell-by-cell safety test more often than obstacles the demonstrations
  // went around.
  void FindSmallIslands() {
    island_.assign(grid_.cells(), -1);
    if (options_.min_hole_cells <= 0) return;
    std::vector<int> seen(grid_.cells(), 0), cells;
    int next = 0;
    for (int seed = 0; seed < grid_.cells(); ++seed) {
      if (Free(seed) || seen[seed]) continue;
      cells.assign(1, seed);
      seen[seed] = 1;
      bool border = false;
      for (std::size_t i = 0; i < cells.size(); ++i) {
        const int x = grid_.Column(cells[i]), y = grid_.Row(cells[i]);
        border = border || x == 0 || y == 0 || x == grid_.nx - 1 || y == grid_.ny - 1;
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            if (!grid_.Inside(x + dx, y + dy)) continue;
            const int n = grid_.Index(x + dx, y + dy);
            if (!Free(n) && !seen[n]) {
              seen[n] = 1;
              cells.push_back(n);
            }
          }
        }
      }
      if (!border && static_cast<int>(cells.size()) < options_.min_hole_cells) {
        for (int c : cells) island_[c] = next;
        ++next;
      }
    }
  }

  // Pieces that border the same small island become one piece: such an
  // island does not split the frontier.
  std::vector<Piece> JoinedAcrossSmallIslands(std::vector<Piece> pieces) const {
    std::vector<int> root(pieces.size());
    for (std::size_t i = 0; i < pieces.size(); ++i) root[i] = static_cast<int>(i);
    const std::function<int(int)> find = [&](int i) {
      return root[i] == i ? i : root[i] = find(root[i]);
    };
    std::map<int, int> piece_of_island;
    bool joined = false;
    for (std::size_t i = 0; i < pieces.size(); ++i) {
      for (int c : pieces[i].cells) {
        const int x = grid_.Column(c), y = grid_.Row(c);
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            if (!grid_.Inside(x + dx, y + dy)) continue;
            const int island = island_[grid_.Index(x + dx, y + dy)];
            if (island < 0) continue;
            const auto [at, inserted] = piece_of_island.insert({island, static_cast<int>(i)});
            if (!inserted && find(at->second) != find(static_cast<int>(i))) {
              root[find(at->second)] = find(static_cast<int>(i));
              joined = true;
            }
          }
        }
      }
    }
    if (!joined) return pieces;
    std::map<int, Piece> merged;
    for (std::size_t i = 0; i < pieces.size(); ++i) {
      Piece& into = merged[find(static_cast<int>(i))];
      into.cells.insert(into.cells.end(), pieces[i].cells.begin(), pieces[i].cells.end());
      into.adjacent.insert(into.adjacent.end(), pieces[i].adjacent.begin(), pieces[i].adjacent.end());
      into.parents.insert(pieces[i].parents.begin(), pieces[i].parents.end());
    }
    std::vector<Piece> out;
    for (auto& [id, piece] : merged) {
      std::sort(piece.adjacent.begin(), piece.adjacent.end());
      piece.adjacent.erase(std::unique(piece.adjacent.begin(), piece.adjacent.end()),
                           piece.adjacent.end());
      std::sort(piece.cells.begin(), piece.cells.end(),
                [this](int a, int b) { return dist_[a] < dist_[b]; });
      out.push_back(std::move(piece));
    }
    return out;
  }

  bool JoinOpenParent(const Piece& piece) {
    std::map<int, int> bordering;  // open region -> adjacent cells in it
    for (int n : piece.adjacent) {
      if (open_[labels_[n]]) ++bordering[labels_[n]];
    }
    std::vector<std::pair<int, int>> order;  // (-cells, region): most first, then lowest id
    for (const auto& [r, cells] : bordering) order.push_back({-cells, r});
    std::sort(order.begin(), order.end());
    for (const auto& [negative_cells, r] : order) {
      if (AllSee(piece.cells, r)) {
        for (int c : piece.cells) labels_[c] = r;
        return true;
      }
    }
    return false;
  }

  // Whether two of a region's frontier pieces (each of at least
  // min_branch_cells) meet again through the cells not yet assigned: then
  // a bounded piece of unsafe space, a hole, lies between them.
  bool AroundHole(const std::vector<Piece>& pieces, const std::vector<int>& ids) const {
    const std::vector<int> significant = SignificantPieces(pieces, ids);
    if (significant.size() < 2) return false;
    std::set<int> seen;
    for (int i : significant) {
      if (!seen.insert(unassigned_component_[pieces[i].cells.front()]).second) return true;
    }
    return false;
  }

  std::vector<int> SignificantPieces(const std::vector<Piece>& pieces,
                                     const std::vector<int>& ids) const {
    std::vector<int> significant;
    for (int i : ids) {
      if (static_cast<int>(pieces[i].cells.size()) >= options_.min_branch_cells) {
        significant.push_back(i);
      }
    }
    return significant;
  }

  // Connected components of the cells not yet in a region (this step's
  // frontier and everything beyond it).
  void LabelUnassigned() {
    unassigned_component_.assign(grid_.cells(), -1);
    int next = 0;
    std::vector<int> stack;
    for (int seed = 0; seed < grid_.cells(); ++seed) {
      if (labels_[seed] != kUnassigned || unassigned_component_[seed] >= 0) continue;
      unassigned_component_[seed] = next;
      stack.assign(1, seed);
      while (!stack.empty()) {
        const int c = stack.back();
        stack.pop_back();
        ForEachMove(grid_, c, [this](int n) { return Free(n); }, [&](int n, double) {
          if (labels_[n] == kUnassigned && unassigned_component_[n] < 0) {
            unassigned_component_[n] = next;
            stack.push_back(n);
          }
        });
      }
      ++next;
    }
  }

  bool AllSee(const std::vector<int>& cells, int r) {
    for (int c : cells) {
      if (!Sees(c, r)) return false;
    }
    return true;
  }

  // Whether a straight segment from c's centre reaches a cell of r's exit
  // boundary through safe cells. Tries the witness of c's shortest-path
  // parent first: neighbouring cells usually see the same boundary point.
  bool Sees(int c, int r) {
    const Eigen::Vector2d from = grid_.Centre(c);
    const auto& exit = exits_[r];
    const auto test = [&](int e) {
      ++tests_;
      return SegmentFree(grid_, safe_, from, grid_.Centre(e));
    };
    const int p = parent_[c];
    if (p >= 0 && witness_[p] >= 0 && std::binary_search(exit.begin(), exit.end(), witness_[p]) &&
        test(witness_[p])) {
      witness_[c] = witness_[p];
      return true;
    }
    if (p >= 0 && std::binary_search(exit.begin(), exit.end(), p)) {
      witness_[c] = p;  // a move between neighbours keeps to free cells
      return true;
    }
    for (int e : exit) {
      if (test(e)) {
        witness_[c] = e;
        return true;
      }
    }
    return false;
  }

  const PlanningGrid& grid_;
  const std::vector<std::uint8_t>& safe_;
  const RegionsOptions& options_;
  const std::vector<double>& dist_;
  const std::vector<int>& parent_;
  std::vector<std::int32_t>& labels_;
  std::vector<int> witness_;
  std::vector<int> component_;
  std::vector<int> island_;  // small unsafe island id per cell, -1 elsewhere
  std::vector<int> unassigned_component_;
  std::vector<std::vector<int>> exits_;
  std::vector<bool> open_;
  long long tests_ = 0;
};

// Whether every cell of `cells` sees some cell of `exit` along a straight
// segment through safe cells.
bool AllSeeExit(const PlanningGrid& grid, const std::vector<std::uint8_t>& safe,
                const std::vector<int>& cells, const std::vector<int>& exit, long long* tests) {
  for (int c : cells) {
    const Eigen::Vector2d from = grid.Centre(c);
    bool seen = false;
    for (int e : exit) {
      ++*tests;
      if (SegmentFree(grid, safe, from, grid.Centre(e))) {
        seen = true;
        break;
      }
    }
    if (!seen) return false;
  }
  return true;
}

// Absorbs regions with fewer than `min_cells` cells (slivers the sweep
// leaves where a frontier runs along a jagged boundary) into a neighbour
// along the successor graph, wherever the merged region keeps the
// visibility invariant: into its successor (when it has one) if all its
// cells see the successor's exit, else it absorbs a predecessor whose exit
// lies wholly in it if all the predecessor's cells see its own exit. Ids
// keep their order, so exits stay in regions nearer the goal. Returns the
// regions merged away.
int MergeSmallRegions(const PlanningGrid& grid, const std::vector<std::uint8_t>& safe,
                      int min_cells, std::vector<std::int32_t>* labels,
                      std::vector<std::vector<int>>* exits, long long* tests) {
  const int count = static_cast<int>(exits->size());
  std::vector<std::vector<int>> cells(count);
  for (int c = 0; c < grid.cells(); ++c) {
    if ((*labels)[c] >= 0) cells[(*labels)[c]].push_back(c);
  }
  std::vector<bool> alive(count, true);
  const auto successors = [&](int r) {
    std::set<int> out;
    for (int e : (*exits)[r]) out.insert((*labels)[e]);
    return out;
  };
  const auto absorb = [&](int into, int from) {
    for (int c : cells[from]) (*labels)[c] = into;
    cells[into].insert(cells[into].end(), cells[from].begin(), cells[from].end());
    cells[from].clear();
    alive[from] = false;
  };
  int merged = 0;
  for (bool changed = true; changed;) {
    changed = false;
    for (int s = 1; s < count; ++s) {
      if (!alive[s] || static_cast<int>(cells[s].size()) >= min_cells) continue;
      const std::set<int> next = successors(s);
      if (next.size() == 1 && *next.begin() > 0 &&
          AllSeeExit(grid, safe, cells[s], (*exits)[*next.begin()], tests)) {
        absorb(*next.begin(), s);
        ++merged;
        changed = true;
        continue;
      }
      for (int t = s + 1; t < count; ++t) {
        if (!alive[t]) continue;
        const std::set<int> of_t = successors(t);
        if (of_t.size() != 1 || *of_t.begin() != s) continue;
        if (!AllSeeExit(grid, safe, cells[t], (*exits)[s], tests)) continue;
        absorb(s, t);
        ++merged;
        changed = true;
        break;
      }
    }
  }
  // Renumber the survivors in order.
  std::vector<int> id(count, -1);
  std::vector<std::vector<int>> kept;
  for (int r = 0; r < count; ++r) {
    if (!alive[r]) continue;
    id[r] = static_cast<int>(kept.size());
    kept.push_back(std::move((*exits)[r]));
  }
  for (auto& label : *labels) {
    if (label >= 0) label = id[label];
  }
  *exits = std::move(kept);
  return merged;
}

// The regions' fields the decomposition does not compute: the planning
// space, the options it was made with and the demonstrations' end points.
Regions RegionsFrame(const SafeSet& safe_set, const RegionsOptions& options, double compromise_width) {
  Regions regions;
  regions.embedding = safe_set.embedding;
  regions.model = safe_set.model;
  regions.grid = safe_set.grid;
  regions.waypoint_policy = options.waypoint;
  regions.compromise_width = compromise_width;
  regions.goal_points.resize(safe_set.demos.demos(), 2);
  for (int s = 0; s < safe_set.demos.demos(); ++s) {
    regions.goal_points.row(s) = safe_set.demos.End(s).transpose();
  }
  return regions;
}

// The safe cells the goal can be reached from are unassigned, the others
// unreachable, the goal's region 0. Returns the number unreachable.
long long LabelReachableCells(const SafeSet& safe_set, const std::vector<double>& dist,
                              const std::vector<int>& goal_cells, std::vector<std::int32_t>* labels) {
  const PlanningGrid& grid = safe_set.grid;
  labels->assign(grid.cells(), Regions::kUnsafe);
  long long unreachable = 0;
  for (int c = 0; c < grid.cells(); ++c) {
    if (!safe_set.Safe(c)) continue;
    if (std::isfinite(dist[c])) {
      (*labels)[c] = kUnassigned;
    } else {
      (*labels)[c] = Regions::kUnreachable;
      ++unreachable;
    }
  }
  for (int c : goal_cells) (*labels)[c] = 0;
  return unreachable;
}

// The regions the sweep and the sliver merge leave, by their exit cells.
struct SweptRegions {
  std::vector<std::vector<int>> exits;
  int swept = 0, merged = 0;
  long long visibility_tests = 0;
};

SweptRegions SweepAndMerge(const SafeSet& safe_set, const RegionsOptions& options,
                           const std::vector<double>& dist, const std::vector<int>& parent,
                           std::vector<std::int32_t>* labels, Reporter& reporter) {
  Sweep sweep(safe_set, options, dist, parent, labels);
  sweep.AddGoal();
  sweep.Run(reporter);
  SweptRegions swept;
  swept.exits = sweep.exits();
  swept.swept = static_cast<int>(swept.exits.size());
  swept.visibility_tests = sweep.visibility_tests();
  if (options.merge_fraction > 0) {
    reporter.Progress(0.8, "merging slivers");
    long long reachable = 0;
    for (auto label : *labels) reachable += label >= 0;
    const int min_cells = static_cast<int>(std::ceil(options.merge_fraction * reachable));
    long long merge_tests = 0;
    swept.merged = MergeSmallRegions(safe_set.grid, safe_set.safe, min_cells, labels, &swept.exits,
                                     &merge_tests);
    swept.visibility_tests += merge_tests;
  }
  return swept;
}

// Each cell's distance to the goal, each region's cell count and the
// distance at which it is entered.
void MeasureRegionCells(const std::vector<double>& dist, int count, Regions* regions) {
  const PlanningGrid& grid = regions->grid;
  const std::vector<std::int32_t>& labels = regions->labels;
  regions->distance.assign(grid.cells(), std::numeric_limits<double>::quiet_NaN());
  regions->cell_count.assign(count, 0);
  regions->entry_distance.assign(count, std::numeric_limits<double>::infinity());
  for (int c = 0; c < grid.cells(); ++c) {
    if (labels[c] == kUnassigned) throw std::logic_error("region sweep left a cell unassigned");
    if (labels[c] < 0) continue;
    regions->distance[c] = dist[c];
    ++regions->cell_count[labels[c]];
    regions->entry_distance[labels[c]] = std::min(regions->entry_distance[labels[c]], dist[c]);
  }
}

// Clearance: distance to the nearest unsafe cell (or the grid's edge).
std::vector<double> Clearance(const SafeSet& safe_set) {
  const PlanningGrid& grid = safe_set.grid;
  std::vector<double> clearance;
  std::vector<std::uint8_t> everywhere(grid.cells(), 1);
  std::vector<int> sources;
  for (int c = 0; c < grid.cells(); ++c) {
    const int x = grid.Column(c), y = grid.Row(c);
    if (!safe_set.Safe(c) || x == 0 || y == 0 || x == grid.nx - 1 || y == grid.ny - 1) {
      sources.push_back(c);
    }
  }
  std::vector<int> unused;
  GridDijkstra(grid, everywhere, sources, &clearance, &unused);
  return clearance;
}

// The safest point of an exit boundary: largest clearance; among nearly
// equal ones (within half a cell) the one nearest the boundary's mean.
int SafestExitCell(const PlanningGrid& grid, const std::vector<int>& exit,
                   const std::vector<double>& clearance) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (int e : exit) mean += grid.Centre(e);
  mean /= static_cast<double>(exit.size());
  double best_clearance = 0.0;
  for (int e : exit) best_clearance = std::max(best_clearance, clearance[e]);
  int best = exit.front();
  double best_offset = std::numeric_limits<double>::infinity();
  for (int e : exit) {
    if (clearance[e] < best_clearance - 0.5 * grid.cell) continue;
    const double offset = (grid.Centre(e) - mean).norm();
    if (offset < best_offset) best = e, best_offset = offset;
  }
  return best;
}

// Each region's exit cells, successors (the regions its exit cells are in),
// and its exit boundary's width and safest point; the goal's centre is the
// end points' mean.
void StoreExits(const std::vector<std::vector<int>>& exits, const std::vector<double>& clearance,
                Regions* regions) {
  const PlanningGrid& grid = regions->grid;
  const int count = static_cast<int>(exits.size());
  regions->boundary_centre.setZero(count, 2);
  regions->boundary_width.assign(count, 0.0);
  regions->boundary_centre.row(0) = regions->goal_points.colwise().mean();
  for (int r = 0; r < count; ++r) {
    const auto& exit = exits[r];
    std::set<std::int64_t> successors;
    for (int e : exit) {
      regions->exit_cells.push_back(e);
      successors.insert(regions->labels[e]);
    }
    regions->exit_offsets.push_back(static_cast<std::int64_t>(regions->exit_cells.size()));
    regions->successors.insert(regions->successors.end(), successors.begin(), successors.end());
    regions->successor_offsets.push_back(static_cast<std::int64_t>(regions->successors.size()));
    if (exit.empty()) continue;
    double diameter = 0.0;
    for (std::size_t i = 0; i < exit.size(); ++i) {
      for (std::size_t j = i + 1; j < exit.size(); ++j) {
        diameter = std::max(diameter, (grid.Centre(exit[i]) - grid.Centre(exit[j])).norm());
      }
    }
    regions->boundary_width[r] = diameter + grid.cell;
    regions->boundary_centre.row(r) = grid.Centre(SafestExitCell(grid, exit, clearance)).transpose();
  }
}

std::string RegionsSummary(const Regions& regions, long long unreachable, int merged, int end_points) {
  const long long in_regions = std::accumulate(regions.cell_count.begin(), regions.cell_count.end(), 0LL);
  std::ostringstream summary;
  summary << regions.count() << " regions (goal included) over " << WithThousands(in_regions) << " of "
          << WithThousands(in_regions + unreachable) << " safe cells";
  if (unreachable > 0) summary << " (" << WithThousands(unreachable) << " not connected to the goal)";
  if (merged > 0) summary << "; " << Counted(merged, "sliver", "slivers") << " merged into neighbours";
  summary << "; goal of " << Counted(regions.cell_count[0], "cell", "cells") << " around "
          << Counted(end_points, "end point", "end points") << "; "
          << Counted(regions.invariants.value("violations", 0LL), "invariant violation",
                     "invariant violations");
  return summary.str();
}

}  // namespace

Regions DecomposeRegions(const SafeSet& safe_set, const RegionsOptions& options,
                         Reporter& reporter) {
  std::string error;
  if (!options.Check(&error)) throw InputError("regions parameters", error);
  const auto t0 = std::chrono::steady_clock::now();
  const PlanningGrid& grid = safe_set.grid;
  if (static_cast<int>(safe_set.safe.size()) != grid.cells()) {
    throw std::logic_error("safe set does not match its grid");
  }
  if (safe_set.demos.demos() == 0) {
    throw InputError("safeset", "has no demonstrations, so there is no goal");
  }
  const double goal_margin = options.goal_margin > 0 ? options.goal_margin : 2.0 * grid.cell;
  const double compromise_width =
      options.compromise_width > 0 ? options.compromise_width : 10.0 * grid.cell;
  Regions regions = RegionsFrame(safe_set, options, compromise_width);

  reporter.Progress(0.0, "forming the goal region");
  // How far an end point in an unsafe cell may stand in a safe cell.
  const double goal_reach = std::max({goal_margin + grid.cell, 8.0 * grid.cell, safe_set.radius});
  const GoalRegion goal = BuildGoal(safe_set, goal_margin, goal_reach, reporter);
  regions.goal_construction = goal.construction;

  // Geodesic distance to the goal through safe cells: its level sets are the
  // positions of the planning frontier, which thereby follows the free space
  // around bends, into branches and around holes.
  std::vector<double> dist;
  std::vector<int> parent;
  GridDijkstra(grid, safe_set.safe, goal.cells, &dist, &parent);
  const long long unreachable = LabelReachableCells(safe_set, dist, goal.cells, &regions.labels);
  const SweptRegions swept = SweepAndMerge(safe_set, options, dist, parent, &regions.labels, reporter);
  MeasureRegionCells(dist, static_cast<int>(swept.exits.size()), &regions);
  StoreExits(swept.exits, Clearance(safe_set), &regions);

  reporter.Progress(0.9, "outlining the regions");
  TraceRegionPolygons(&regions);
  regions.invariants = CheckRegionInvariants(regions, &safe_set);

  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  reporter.Info("decomposed in " + Significant(seconds, 3) + " s");
  regions.cost = {{"visibility_tests", swept.visibility_tests},
                  {"regions_swept", swept.swept},
                  {"regions_merged", swept.merged},
                  {"cells", grid.cells()}};
  regions.summary = RegionsSummary(regions, unreachable, swept.merged, safe_set.demos.demos());
  reporter.Progress(1.0, "regions done");
  return regions;
}

namespace {

// Each region's exit cells and successors, from the offset lists.
struct RegionLinks {
  std::vector<std::vector<int>> exits;
  std::vector<std::set<int>> successors;
};

RegionLinks LinksOf(const Regions& regions) {
  const int count = regions.count();
  RegionLinks links;
  links.exits.resize(count);
  links.successors.resize(count);
  for (int r = 0; r < count; ++r) {
    for (auto k = regions.exit_offsets[r]; k < regions.exit_offsets[r + 1]; ++k) {
      links.exits[r].push_back(static_cast<int>(regions.exit_cells[k]));
    }
    for (auto k = regions.successor_offsets[r]; k < regions.successor_offsets[r + 1]; ++k) {
      links.successors[r].insert(static_cast<int>(regions.successors[k]));
    }
  }
  return links;
}

// Unreachable cells must really be cut off from the goal, and cells in
// regions connected to it.
long long WronglyUnreachable(const PlanningGrid& grid, const std::vector<std::uint8_t>& safe,
                             const std::vector<std::int32_t>& labels) {
  long long wrongly_unreachable = 0;
  std::vector<int> goal;
  for (int c = 0; c < grid.cells(); ++c) {
    if (labels[c] == 0) goal.push_back(c);
  }
  std::vector<double> d;
  std::vector<int> parent;
  GridDijkstra(grid, safe, goal, &d, &parent);
  for (int c = 0; c < grid.cells(); ++c) {
    if (labels[c] == Regions::kUnreachable && std::isfinite(d[c])) ++wrongly_unreachable;
    if (labels[c] >= 0 && !std::isfinite(d[c])) ++wrongly_unreachable;
  }
  return wrongly_unreachable;
}

struct ExitViolations {
  long long missing = 0, not_nearer = 0, not_adjacent = 0;
};

// Exit boundaries: non-empty (but for the goal), in regions with smaller
// ids that are listed as successors, touching the region.
ExitViolations CheckExits(const PlanningGrid& grid, const std::vector<std::uint8_t>& safe,
                          const std::vector<std::int32_t>& labels, const RegionLinks& links) {
  const int count = static_cast<int>(links.exits.size());
  ExitViolations v;
  for (int r = 0; r < count; ++r) {
    if (r > 0 && links.exits[r].empty()) ++v.missing;
    if (r == 0 && !links.exits[r].empty()) ++v.not_nearer;
    for (int e : links.exits[r]) {
      const int owner = labels[e];
      if (owner < 0 || owner >= r || !links.successors[r].count(owner)) ++v.not_nearer;
    }
  }
  std::vector<std::uint8_t> touches(count, 0);
  for (int c = 0; c < grid.cells(); ++c) {
    const int r = labels[c];
    if (r <= 0) continue;
    const std::vector<int>& exit = links.exits[r];
    ForEachMove(grid, c, [&](int n) { return safe[n] != 0; }, [&](int n, double) {
      if (!touches[r] && std::binary_search(exit.begin(), exit.end(), n)) touches[r] = 1;
    });
  }
  for (int r = 1; r < count; ++r) v.not_adjacent += !links.exits[r].empty() && !touches[r];
  return v;
}

// Visibility: every cell of a region sees a cell of its exit boundary.
long long CellsNotSeeingExit(const PlanningGrid& grid, const std::vector<std::uint8_t>& safe,
                             const std::vector<std::int32_t>& labels,
                             const std::vector<std::vector<int>>& exits) {
  long long not_visible = 0;
  for (int c = 0; c < grid.cells(); ++c) {
    const int r = labels[c];
    if (r <= 0) continue;
    const Eigen::Vector2d from = grid.Centre(c);
    bool seen = false;
    for (int e : exits[r]) {
      if (SegmentFree(grid, safe, from, grid.Centre(e))) {
        seen = true;
        break;
      }
    }
    not_visible += !seen;
  }
  return not_visible;
}

// Acyclicity of the successor graph, by depth-first search (independent
// of the id order the sweep produces): the back edges found.
long long CountCycles(const std::vector<std::set<int>>& successors) {
  const int count = static_cast<int>(successors.size());
  long long cycles = 0;
  std::vector<int> state(count, 0);
  std::vector<std::pair<int, std::set<int>::const_iterator>> stack;
  for (int start = 0; start < count; ++start) {
    if (state[start]) continue;
    state[start] = 1;
    stack.push_back({start, successors[start].begin()});
    while (!stack.empty()) {
      auto& [r, it] = stack.back();
      if (it == successors[r].end()) {
        state[r] = 2;
        stack.pop_back();
        continue;
      }
      const int s = *it++;
      if (s < 0 || s >= count) continue;
      if (state[s] == 1) {
        ++cycles;
      } else if (state[s] == 0) {
        state[s] = 1;
        stack.push_back({s, successors[s].begin()});
      }
    }
  }
  return cycles;
}

// Every region reaches the goal through its successors: those that do not.
long long RegionsNotReachingGoal(const std::vector<std::set<int>>& successors) {
  const int count = static_cast<int>(successors.size());
  std::vector<std::uint8_t> reaches(count, 0);
  reaches[0] = 1;
  for (int pass = 0; pass < count; ++pass) {
    bool changed = false;
    for (int r = 1; r < count; ++r) {
      if (reaches[r]) continue;
      for (int s : successors[r]) {
        if (s >= 0 && s < count && reaches[s]) {
          reaches[r] = 1;
          changed = true;
          break;
        }
      }
    }
    if (!changed) break;
  }
  long long not_reaching_goal = 0;
  for (int r = 0; r < count; ++r) not_reaching_goal += !reaches[r];
  return not_reaching_goal;
}

}  // namespace

nlohmann::json CheckRegionInvariants(const Regions& regions, const SafeSet* safe_set) {
  const PlanningGrid& grid = regions.grid;
  const int count = regions.count();
  const auto& labels = regions.labels;
  std::vector<std::uint8_t> safe(grid.cells(), 0);
  for (int c = 0; c < grid.cells(); ++c) safe[c] = labels[c] != Regions::kUnsafe;

  long long safe_cells = 0, in_region = 0, unreachable = 0, mask_mismatch = 0;
  for (int c = 0; c < grid.cells(); ++c) {
    safe_cells += safe[c];
    in_region += labels[c] >= 0;
    unreachable += labels[c] == Regions::kUnreachable;
    if (safe_set != nullptr && safe_set->Safe(c) != (safe[c] != 0)) ++mask_mismatch;
  }
  const long long wrongly_unreachable = WronglyUnreachable(grid, safe, labels);
  const RegionLinks links = LinksOf(regions);
  const ExitViolations exit = CheckExits(grid, safe, labels, links);
  const long long not_visible = CellsNotSeeingExit(grid, safe, labels, links.exits);
  const long long cycles = CountCycles(links.successors);
  const long long not_reaching_goal = RegionsNotReachingGoal(links.successors);

  const long long violations = mask_mismatch + wrongly_unreachable + exit.missing + exit.not_nearer +
                               exit.not_adjacent + not_visible + cycles + not_reaching_goal;
  const long long reachable = safe_cells - unreachable;
  nlohmann::json j = {
      {"regions", count},
      {"safe_cells", safe_cells},
      {"cells_in_regions", in_region},
      {"unreachable_cells", unreachable},
      // Cells in regions over every safe cell: a safe cell cut off from the
      // goal counts against it.
      {"coverage", safe_cells > 0 ? static_cast<double>(in_region) / safe_cells : 1.0},
      {"reachable_cells", reachable},
      {"cells_not_visible", not_visible},
      {"exits_missing", exit.missing},
      {"exit_cells_not_nearer_goal", exit.not_nearer},
      {"exits_not_touching_region", exit.not_adjacent},
      {"cycles", cycles},
      {"regions_not_reaching_goal", not_reaching_goal},
      {"unreachable_mislabelled", wrongly_unreachable},
      {"violations", violations}};
  if (safe_set != nullptr) j["safe_mask_mismatch"] = mask_mismatch;
  return j;
}

}  // namespace demoplan
