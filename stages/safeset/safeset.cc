#include "stages/safeset/safeset.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "common/format.h"
#include "stages/safeset/robot_safe_area.h"

namespace demoplan {

bool SafeSetOptions::Check(std::string* error) const { return SafeSetParams().Check(*this, error); }

const ParamTable<SafeSetOptions>& SafeSetParams() {
  static const ParamTable<SafeSetOptions> table =
      ParamTable<SafeSetOptions>("safeset")
          .Choice("planning.embedding", &SafeSetOptions::embedding, PlanningEmbeddingChoices(),
                  kPlanningEmbeddingMeaning)
          .Choice("model", &SafeSetOptions::model, {"ball", "robot"},
                  "robot: a cell is safe when the configuration lifted from it keeps the "
                  "robot inside the workspace swept during the demonstrations and inside its "
                  "joint limits; ball: within safeset.radius of a demonstration (datasets "
                  "without a robot model always use ball)")
          .Double("radius", &SafeSetOptions::radius, 0.0, 1e9,
                  "ball radius, planning units; 0: 4% of the embedding's larger extent")
          .Double("resolution", &SafeSetOptions::resolution, 0.0, 1e9,
                  "grid cell size, planning units; 0: 1/160 of the embedding's larger extent")
          .Bool("segments", &SafeSetOptions::segments,
                "ball model: also safe near the segments between consecutive points of a "
                "demonstration")
          .Bool("within_triangulation", &SafeSetOptions::within_triangulation,
                "ball model: cells outside the lift triangulation are unsafe (the robot "
                "model always requires it)")
          .Double("margin", &SafeSetOptions::margin, 0.0, 1e9,
                  "grid bounds: the embedding's bounding box widened by this (planning "
                  "units); 0: the radius plus two cells")
          // The regions stage sweeps every cell: 4 M cells take it under a
          // minute, 16 M a few minutes (with progress); more is refused.
          .Int("max_cells", &SafeSetOptions::max_cells, 1, 16000000,
               "refuse grids with more cells than this (at most 16,000,000)")
          .Double("octree_resolution_m", &SafeSetOptions::octree_resolution_m, 1e-4, 1.0,
                  "robot model: voxel size of the swept-volume octree, m")
          .Double("buffer_m", &SafeSetOptions::buffer_m, 0.0, 1.0,
                  "robot model: known-free space is the swept volume dilated by this, m")
          .Double("joint_limit_tolerance", &SafeSetOptions::joint_limit_tolerance, 0.0, 1.0,
                  "robot model: how far (rad or m) a lifted configuration may pass a joint "
                  "limit")
          .Int("max_mesh_mb", &SafeSetOptions::max_mesh_mb, 1, 1 << 16,
               "robot model: the largest collision mesh file read, MB");
  return table;
}

PlanningDemos PlanningDemonstrations(const Embeddings& embeddings, const Trajectories& trajectories,
                                     const std::string& embedding) {
  auto it = embeddings.methods.find(embedding);
  if (it == embeddings.methods.end()) {
    throw InputError("planning.embedding",
                     "the embedding artifact has no '" + embedding + "' embedding");
  }
  const MethodEmbedding& method = it->second;
  if (method.coords.cols() < 2) {
    throw InputError("planning.embedding",
                     "the '" + embedding + "' embedding has " +
                         std::to_string(method.coords.cols()) +
                         " dimension(s); planning needs 2 (embed.dims >= 2)");
  }
  if (!method.coords.leftCols(2).allFinite()) {
    throw InputError("planning.embedding",
                     "the '" + embedding + "' embedding has non-finite coordinates");
  }
  const std::vector<int> offsets = trajectories.SessionOffsets();
  const int samples = offsets.back();
  // Stacked row -> embedded point (rows dropped by connectivity repair
  // have none).
  std::vector<int> point_of_row(samples, -1);
  for (std::size_t i = 0; i < method.point_index.size(); ++i) {
    const auto row = method.point_index[i];
    if (row < 0 || row >= samples) {
      throw InputError("planning.embedding",
                       "embedded point " + std::to_string(i) + " refers to trajectory row " +
                           std::to_string(row) + ", but the trajectories have " +
                           std::to_string(samples) + " samples");
    }
    point_of_row[row] = static_cast<int>(i);
  }
  PlanningDemos demos;
  std::vector<Eigen::Vector2d> points;
  for (std::size_t s = 0; s + 1 < offsets.size(); ++s) {
    const std::size_t before = points.size();
    for (int row = offsets[s]; row < offsets[s + 1]; ++row) {
      const int p = point_of_row[row];
      if (p >= 0) points.emplace_back(method.coords(p, 0), method.coords(p, 1));
    }
    if (points.size() == before) continue;  // a session left out of the embedding
    demos.offsets.push_back(static_cast<std::int64_t>(points.size()));
    demos.session_ids.push_back(trajectories.sessions[s].id);
  }
  if (points.empty()) {
    throw InputError("planning.embedding", "the '" + embedding + "' embedding has no points");
  }
  demos.points.resize(static_cast<Eigen::Index>(points.size()), 2);
  for (std::size_t i = 0; i < points.size(); ++i) {
    demos.points.row(static_cast<Eigen::Index>(i)) = points[i].transpose();
  }
  return demos;
}

PlanningGrid GridAround(const Eigen::MatrixX2d& points, double cell, double margin,
                        int max_cells) {
  const Eigen::Vector2d lo = points.colwise().minCoeff().transpose();
  const Eigen::Vector2d hi = points.colwise().maxCoeff().transpose();
  PlanningGrid grid;
  grid.cell = cell;
  const Eigen::Vector2d span = hi - lo + Eigen::Vector2d::Constant(2.0 * margin);
  const double nx = std::max(1.0, std::ceil(span.x() / cell));
  const double ny = std::max(1.0, std::ceil(span.y() / cell));
  if (nx * ny > max_cells) {
    std::ostringstream text;
    text << "a cell size of " << cell << " gives a " << nx << " x " << ny
         << " grid, more than safeset.max_cells = " << max_cells
         << " cells; choose a larger safeset.resolution";
    throw InputError("safeset.resolution", text.str());
  }
  grid.nx = static_cast<int>(nx);
  grid.ny = static_cast<int>(ny);
  // Centre the box in the grid.
  const Eigen::Vector2d centre = 0.5 * (lo + hi);
  grid.origin = centre - 0.5 * cell * Eigen::Vector2d(grid.nx, grid.ny);
  return grid;
}

namespace {

void MarkCrossedCells(const PlanningGrid& grid, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                      std::vector<std::uint8_t>* cells) {
  const Eigen::Vector2d pa = (a - grid.origin) / grid.cell, pb = (b - grid.origin) / grid.cell;
  int x = static_cast<int>(std::floor(pa.x())), y = static_cast<int>(std::floor(pa.y()));
  const auto mark = [&](int cx, int cy) {
    if (grid.Inside(cx, cy)) (*cells)[grid.Index(cx, cy)] = 1;
  };
  // t_x, t_y: the segment parameter (0 at a, 1 at b) where it next enters
  // a new column or row; the cells entered at t <= 1 are the ones crossed.
  const double dx = pb.x() - pa.x(), dy = pb.y() - pa.y();
  const int step_x = dx > 0 ? 1 : -1, step_y = dy > 0 ? 1 : -1;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double t_x = dx == 0 ? kInf : (dx > 0 ? (x + 1 - pa.x()) / dx : (pa.x() - x) / -dx);
  double t_y = dy == 0 ? kInf : (dy > 0 ? (y + 1 - pa.y()) / dy : (pa.y() - y) / -dy);
  const double dt_x = dx == 0 ? kInf : 1.0 / std::abs(dx), dt_y = dy == 0 ? kInf : 1.0 / std::abs(dy);
  constexpr double kTie = 1e-9;
  mark(x, y);
  while (std::min(t_x, t_y) <= 1.0) {
    if (std::abs(t_x - t_y) <= kTie) {  // through a corner (both finite here)
      mark(x + step_x, y);
      mark(x, y + step_y);
      x += step_x, y += step_y, t_x += dt_x, t_y += dt_y;
    } else if (t_x < t_y) {
      x += step_x, t_x += dt_x;
    } else {
      y += step_y, t_y += dt_y;
    }
    mark(x, y);
  }
  mark(static_cast<int>(std::floor(pb.x())), static_cast<int>(std::floor(pb.y())));
}

}  // namespace

std::vector<std::uint8_t> DemonstratedCells(const PlanningGrid& grid, const PlanningDemos& demos,
                                            const std::vector<std::uint8_t>& admissible,
                                            std::vector<std::uint8_t>* crossed) {
  constexpr int kShift = 8;  // sub-cell precision of the rasterised vertices
  cv::Mat mask = cv::Mat::zeros(grid.ny, grid.nx, CV_8U);
  std::vector<cv::Point> line;
  const auto draw = [&] {
    if (line.empty()) return;
    if (line.size() == 1) line.push_back(line.front());
    cv::polylines(mask, line, false, cv::Scalar(1), 1, cv::LINE_4, kShift);
    line.clear();
  };
  for (int s = 0; s < demos.demos(); ++s) {
    for (auto i = demos.offsets[s]; i < demos.offsets[s + 1]; ++i) {
      if (!admissible.empty() && !admissible[static_cast<std::size_t>(i)]) {
        draw();
        continue;
      }
      // Cell (ix, iy) is pixel (column ix, row iy); pixel centres sit at
      // integer coordinates, cell centres half a cell into the cell.
      const Eigen::Vector2d p = (demos.points.row(i).transpose() - grid.origin) / grid.cell -
                                Eigen::Vector2d::Constant(0.5);
      line.emplace_back(static_cast<int>(std::lround(p.x() * (1 << kShift))),
                        static_cast<int>(std::lround(p.y() * (1 << kShift))));
    }
    draw();
  }
  if (crossed != nullptr) {
    // Exactly the cells each segment passes through (Amanatides & Woo's
    // traversal; at a corner both cells beside it): the raster above joins
    // the rounded vertices and may pass a cell beside the true path.
    crossed->assign(grid.cells(), 0);
    for (int s = 0; s < demos.demos(); ++s) {
      for (auto i = demos.offsets[s]; i + 1 < demos.offsets[s + 1]; ++i) {
        if (!admissible.empty() && (!admissible[i] || !admissible[i + 1])) continue;
        MarkCrossedCells(grid, demos.points.row(i).transpose(), demos.points.row(i + 1).transpose(),
                         crossed);
      }
      const auto last = demos.offsets[s + 1] - 1;
      if (admissible.empty() || admissible[last]) {
        const int c = grid.CellOf(demos.points.row(last).transpose());
        if (c >= 0) (*crossed)[c] = 1;
      }
    }
    for (int c = 0; c < grid.cells(); ++c) {
      if ((*crossed)[c]) mask.data[c] = 1;
    }
  }
  cv::dilate(mask, mask, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
  return std::vector<std::uint8_t>(mask.datastart, mask.dataend);
}

std::vector<std::uint8_t> BallSafeCells(const PlanningGrid& grid, const PlanningDemos& demos,
                                        double radius, bool segments) {
  std::vector<std::uint8_t> safe(grid.cells(), 0);
  const double r2 = radius * radius;
  // Marks the cells whose centre lies within the radius of segment a-b
  // (a point when a == b), visiting only the segment's widened bounding box.
  const auto mark = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    const Eigen::Vector2d lo = a.cwiseMin(b) - Eigen::Vector2d::Constant(radius);
    const Eigen::Vector2d hi = a.cwiseMax(b) + Eigen::Vector2d::Constant(radius);
    const int x0 = std::max(0, static_cast<int>(std::floor((lo.x() - grid.origin.x()) / grid.cell)));
    const int y0 = std::max(0, static_cast<int>(std::floor((lo.y() - grid.origin.y()) / grid.cell)));
    const int x1 = std::min(grid.nx - 1,
                            static_cast<int>(std::floor((hi.x() - grid.origin.x()) / grid.cell)));
    const int y1 = std::min(grid.ny - 1,
                            static_cast<int>(std::floor((hi.y() - grid.origin.y()) / grid.cell)));
    const Eigen::Vector2d ab = b - a;
    const double len2 = ab.squaredNorm();
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const int c = grid.Index(x, y);
        if (safe[c]) continue;
        const Eigen::Vector2d p = grid.Centre(c);
        const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
        if ((a + t * ab - p).squaredNorm() <= r2) safe[c] = 1;
      }
    }
  };
  for (int s = 0; s < demos.demos(); ++s) {
    for (auto i = demos.offsets[s]; i < demos.offsets[s + 1]; ++i) {
      const Eigen::Vector2d p = demos.points.row(i).transpose();
      if (segments && i + 1 < demos.offsets[s + 1]) {
        mark(p, demos.points.row(i + 1).transpose());
      } else {
        mark(p, p);
      }
    }
  }
  return safe;
}

namespace {

// Under the robot model a logged configuration beyond the model's joint
// limits (by more than the tolerance) is not known to be admissible: per
// embedded sample in trajectory order, 1 where it is admissible; empty
// where every sample is (the ball model, or no limits).
std::vector<std::uint8_t> AdmissibleSamples(const Embeddings& embeddings, const Trajectories& trajectories,
                                            const SafeSetOptions& options) {
  std::vector<std::uint8_t> admissible;
  if (options.model != "robot" || trajectories.lower.size() != trajectories.channels()) return admissible;
  const std::vector<int> offsets = trajectories.SessionOffsets();
  std::vector<int> point_of_row(offsets.back(), -1);
  const auto& method = embeddings.methods.at(options.embedding);
  for (std::size_t i = 0; i < method.point_index.size(); ++i) {
    point_of_row[method.point_index[i]] = static_cast<int>(i);
  }
  const Eigen::MatrixXd stacked = trajectories.Stacked();
  for (int row = 0; row < stacked.rows(); ++row) {
    if (point_of_row[row] < 0) continue;
    bool inside = true;
    for (int j = 0; j < trajectories.channels(); ++j) {
      const double v = stacked(row, j), tol = options.joint_limit_tolerance;
      // NaN limits compare false: no limit.
      if (v < trajectories.lower(j) - tol || v > trajectories.upper(j) + tol) inside = false;
    }
    admissible.push_back(inside ? 1 : 0);
  }
  return admissible;
}

struct CellCounts {
  long long liftable = 0, demonstrated = 0;
};

// A demonstrated cell lifts by interpolating the demonstrations that cross
// it, even where its centre is just outside the triangulation.
CellCounts MarkLiftable(const LiftMap& lift, SafeSet* result) {
  const PlanningGrid& grid = result->grid;
  result->liftable.assign(grid.cells(), 0);
  CellCounts counts;
  for (int c = 0; c < grid.cells(); ++c) {
    result->liftable[c] = result->demonstrated[c] != 0 || lift.Locate(grid.Centre(c)).has_value() ? 1 : 0;
    counts.liftable += result->liftable[c];
    counts.demonstrated += result->demonstrated[c];
  }
  return counts;
}

// The ball model: the cells within the radius of a demonstration, and the
// demonstrated ones; with safeset.within_triangulation only those that lift.
// The summary's first part.
std::string BallSafeSet(const SafeSetOptions& options, double radius, double cell, const CellCounts& counts,
                        SafeSet* result) {
  const PlanningGrid& grid = result->grid;
  result->radius = radius;
  result->safe = BallSafeCells(grid, result->demos, radius, options.segments);
  long long ball = 0, outside = 0;
  for (int c = 0; c < grid.cells(); ++c) {
    if (result->demonstrated[c]) result->safe[c] = 1;
    if (!result->safe[c]) continue;
    ++ball;
    if (options.within_triangulation && !result->liftable[c]) {
      result->safe[c] = 0;
      ++outside;
    }
  }
  result->cost = {{"cells", grid.cells()},
                  {"cells_in_triangulation", counts.liftable},
                  {"cells_within_radius", ball},
                  {"rejected_outside_triangulation", outside}};
  std::ostringstream summary;
  summary << "ball model (radius " << Decimal(radius, 3) << (options.segments ? ", segments" : "")
          << "): " << WithThousands(result->SafeCount()) << " of " << WithThousands(grid.cells())
          << " cells safe (" << grid.nx << " x " << grid.ny << ", cell " << Decimal(cell, 3) << ")";
  if (outside > 0) summary << "; " << WithThousands(outside) << " outside the triangulation";
  return summary.str();
}

// The robot model: the cells whose lifted configuration keeps the robot
// inside its swept volume. The cells the path itself crosses hold
// demonstrated (admissible) configurations, known free; the cells beside
// them are judged by their lifted configuration like any other. The
// summary's first part.
std::string RobotSafeSet(const LiftMap& lift, const Trajectories& trajectories, const SafeSetOptions& options,
                         const std::vector<std::uint8_t>& crossed, double cell, const CellCounts& counts,
                         Reporter& reporter, SafeSet* result) {
  const PlanningGrid& grid = result->grid;
  RobotSafeArea area = RobotSafeCells(grid, result->liftable, lift, trajectories, options, reporter);
  result->safe = std::move(area.safe);
  for (int c = 0; c < grid.cells(); ++c) {
    if (crossed[c]) result->safe[c] = 1;
  }
  result->cost = std::move(area.cost);
  result->cost["cells"] = grid.cells();
  result->cost["cells_in_triangulation"] = counts.liftable;
  std::ostringstream summary;
  summary << "robot model: " << WithThousands(result->SafeCount()) << " of " << WithThousands(grid.cells())
          << " cells safe (" << grid.nx << " x " << grid.ny << ", cell " << Decimal(cell, 3) << "); " << area.brief;
  return summary.str();
}

// Reachability: the 8-connected components of the safe cells; a safe cell
// in a component without a demonstration's end cannot reach the goal. The
// summary's part on it.
std::string CheckReachability(const CellCounts& counts, SafeSet* result) {
  const PlanningGrid& grid = result->grid;
  cv::Mat safe(grid.ny, grid.nx, CV_8U, result->safe.data());
  cv::Mat labels;
  const int components = cv::connectedComponents(safe, labels, 8, CV_32S) - 1;
  std::vector<std::uint8_t> has_end(static_cast<std::size_t>(components) + 1, 0);
  for (int s = 0; s < result->demos.demos(); ++s) {
    const int c = grid.CellOf(result->demos.End(s));
    if (c >= 0) has_end[labels.ptr<int>()[c]] = 1;
  }
  long long cut_off = 0;
  for (int c = 0; c < grid.cells(); ++c) {
    const int label = labels.ptr<int>()[c];
    if (label > 0 && !has_end[label]) ++cut_off;
  }
  result->cost["demonstrated_cells"] = counts.demonstrated;
  result->cost["safe_components"] = components;
  result->cost["safe_cells_apart_from_every_end"] = cut_off;
  std::ostringstream summary;
  summary << "; " << WithThousands(counts.demonstrated) << " demonstrated cells; "
          << Counted(components, "component", "components");
  if (cut_off > 0) summary << " (" << WithThousands(cut_off) << " safe cells apart from every demonstration end)";
  return summary.str();
}

}  // namespace

SafeSet ComputeSafeSet(const Embeddings& embeddings, const LiftMap& lift,
                       const Trajectories& trajectories, const SafeSetOptions& options,
                       Reporter& reporter) {
  std::string error;
  if (!options.Check(&error)) throw InputError("safeset parameters", error);
  if (lift.data().embedding != options.embedding) {
    throw InputError("planning.embedding",
                     "the lift map was built on the '" + lift.data().embedding +
                         "' embedding, not '" + options.embedding + "'");
  }
  SafeSet result;
  result.embedding = options.embedding;
  result.demos = PlanningDemonstrations(embeddings, trajectories, options.embedding);
  const Eigen::MatrixX2d& points = result.demos.points;
  const Eigen::Vector2d extent = points.colwise().maxCoeff() - points.colwise().minCoeff();
  const double larger = std::max(extent.maxCoeff(), 1e-12);
  const double cell = options.resolution > 0 ? options.resolution : larger / 160.0;
  const double radius = options.radius > 0 ? options.radius : 0.04 * larger;
  const double margin = options.margin > 0 ? options.margin : radius + 2.0 * cell;
  result.grid = GridAround(points, cell, margin, options.max_cells);

  reporter.Progress(0.02, "locating grid cells in the lift triangulation");
  const std::vector<std::uint8_t> admissible = AdmissibleSamples(embeddings, trajectories, options);
  std::vector<std::uint8_t> crossed;
  result.demonstrated = DemonstratedCells(result.grid, result.demos, admissible, &crossed);
  const CellCounts counts = MarkLiftable(lift, &result);

  result.model = options.model;
  if (result.model == "robot" && trajectories.robot_urdf.empty()) {
    result.model = "ball";
    result.model_note = "the dataset has no robot model: ball model used";
    reporter.Warn("safeset: " + result.model_note);
  }
  std::string summary = result.model == "ball"
                            ? BallSafeSet(options, radius, cell, counts, &result)
                            : RobotSafeSet(lift, trajectories, options, crossed, cell, counts, reporter, &result);
  summary += CheckReachability(counts, &result);
  if (!result.model_note.empty()) summary += "; " + result.model_note;
  result.summary = summary;
  reporter.Progress(1.0, "safe set done");
  return result;
}

}  // namespace demoplan
