#include "testing/synthetic_world.h"

#include <cmath>
#include <algorithm>
#include <random>

#include <Eigen/SVD>

namespace demoplan {

namespace {

// Demonstrations: a shared 7-D motion, each session shifted, warped in
// time and jittered; the second half of the sessions less consistent.
Trajectories MakeDemonstrations(int sessions, int channels, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  Trajectories traj;
  traj.dataset_name = "synthetic";
  for (int c = 0; c < channels; ++c) {
    traj.channel_names.push_back("J" + std::to_string(c + 1));
    traj.channel_units.push_back("rad");
  }
  traj.lower = Eigen::VectorXd::Constant(channels, -1.6);
  traj.upper = Eigen::VectorXd::Constant(channels, 1.6);
  traj.velocity_limit = Eigen::VectorXd::Constant(channels, 1.0);
  for (int s = 0; s < sessions; ++s) {
    Session session;
    session.id = "s" + std::to_string(s + 1);
    session.demonstrator = "d" + std::to_string(s / 2 + 1);
    session.skill = s < sessions / 2 ? "experienced" : "inexperienced";
    const double wobble = s < sessions / 2 ? 0.02 : 0.07;
    const int n = 180 + 15 * s;
    session.time_s.resize(n);
    session.q.resize(n, channels);
    const double offset = 0.05 * noise(rng), warp = 1.0 + 0.1 * noise(rng);
    for (int i = 0; i < n; ++i) {
      const double t = static_cast<double>(i) / (n - 1);
      const double u = std::pow(t, warp);
      session.time_s(i) = 0.01 * i;
      for (int c = 0; c < channels; ++c) {
        session.q(i, c) = 0.9 * std::sin(2 * M_PI * (0.4 + 0.1 * c) * u + c) + 0.3 * u + offset +
                          wobble * noise(rng) * 0.3 + (c == 2 ? 0.7 * u : 0.0);
      }
    }
    traj.sessions.push_back(session);
  }
  return traj;
}

// The stacked samples' first two principal axes, as the SVD embedding.
struct PrincipalAxes {
  Eigen::RowVectorXd mean;
  Eigen::MatrixXd axes;  // channels x 2
};

PrincipalAxes PrincipalAxesOf(const Eigen::MatrixXd& stacked) {
  PrincipalAxes pa;
  pa.mean = stacked.colwise().mean();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(stacked.rowwise() - pa.mean, Eigen::ComputeThinV);
  pa.axes = svd.matrixV().leftCols(2);
  return pa;
}

// Each session's SVD path, an Isomap-like bend of it, and a planning path
// that runs left to right with a session's offset.
void AddSessionPaths(const Trajectories& traj, const Eigen::MatrixXd& svd_coords, SyntheticWorld& w) {
  const std::vector<int> offsets = traj.SessionOffsets();
  const int sessions = static_cast<int>(traj.sessions.size());
  for (int s = 0; s < sessions; ++s) {
    const int a = offsets[s], n = offsets[s + 1] - offsets[s];
    const std::string label = traj.sessions[s].id + " (" + traj.sessions[s].demonstrator + ", " +
                              traj.sessions[s].skill + ")";
    Eigen::MatrixX2d svd_path = svd_coords.middleRows(a, n);
    Eigen::MatrixX2d iso(n, 2), st(n, 2);
    for (int i = 0; i < n; ++i) {
      const double t = static_cast<double>(i) / (n - 1);
      iso(i, 0) = svd_path(i, 0) * 1.3 + 0.3 * std::sin(svd_path(i, 1) * 2);
      iso(i, 1) = svd_path(i, 1) * 0.8 + 0.2 * t;
      st(i, 0) = 4 * t - 2 + 0.06 * s;
      st(i, 1) = 0.8 * std::sin(3 * M_PI * t) * (1 + 0.03 * s) + 0.03 * (s - sessions / 2.0);
    }
    for (auto* set : {&w.svd_paths, &w.isomap_paths, &w.planning_paths}) set->labels.push_back(label);
    w.svd_paths.paths.push_back(svd_path);
    w.isomap_paths.paths.push_back(iso);
    w.planning_paths.paths.push_back(st);
  }
}

// Correspondences: each sample to the sample at the same progress of the
// next session.
std::vector<plot::Segment> CorrespondenceLinks(const SessionPaths& svd_paths) {
  std::vector<plot::Segment> links;
  for (std::size_t s = 0; s + 1 < svd_paths.paths.size(); ++s) {
    const auto& p = svd_paths.paths[s];
    const auto& q = svd_paths.paths[s + 1];
    for (Eigen::Index i = 0; i < p.rows(); i += 3) {
      const Eigen::Index j = i * (q.rows() - 1) / (p.rows() - 1);
      links.push_back({p(i, 0), p(i, 1), q(j, 0), q(j, 1)});
    }
  }
  return links;
}

constexpr int kPlanSamples = 60;

// A plan: the mean planning path from a start between the sessions,
// lifted by averaging the sessions' configurations at the same progress.
// Sets w.plan_planning and returns the plan's configurations.
Eigen::MatrixXd MakeMeanPlan(const Trajectories& traj, SyntheticWorld& w) {
  const int sessions = static_cast<int>(traj.sessions.size());
  const int channels = static_cast<int>(traj.channel_names.size());
  w.plan_planning.resize(kPlanSamples, 2);
  Eigen::MatrixXd plan_q = Eigen::MatrixXd::Zero(kPlanSamples, channels);
  for (int i = 0; i < kPlanSamples; ++i) {
    const double t = 0.1 + 0.9 * i / (kPlanSamples - 1.0);
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    for (int s = 0; s < sessions; ++s) {
      const auto& p = w.planning_paths.paths[s];
      const Eigen::Index k = static_cast<Eigen::Index>(std::lround(t * (p.rows() - 1)));
      sum += p.row(k).transpose();
      plan_q.row(i) += traj.sessions[s].q.row(k) / sessions;
    }
    w.plan_planning.row(i) = (sum / sessions).transpose();
  }
  return plan_q;
}

// The triangulation: a regular grid over the planning paths' box.
LiftMapData GridTriangulation(const Trajectories& traj) {
  const int gx = 24, gy = 12;
  const int channels = static_cast<int>(traj.channel_names.size());
  LiftMapData lift;
  lift.embedding = "stisomap";
  lift.channel_names = traj.channel_names;
  lift.vertex_coords.resize((gx + 1) * (gy + 1), 2);
  lift.vertex_configurations = Eigen::MatrixXd::Zero((gx + 1) * (gy + 1), channels);
  for (int j = 0; j <= gy; ++j) {
    for (int i = 0; i <= gx; ++i) {
      lift.vertex_coords.row(j * (gx + 1) + i) << -2.1 + 4.5 * i / gx, -1.0 + 2.0 * j / gy;
    }
  }
  for (int j = 0; j < gy; ++j) {
    for (int i = 0; i < gx; ++i) {
      const int a = j * (gx + 1) + i, b = a + 1, c = a + gx + 1, d = c + 1;
      lift.triangles.push_back({a, b, d});
      lift.triangles.push_back({a, d, c});
    }
  }
  lift.vertex_members.assign(lift.vertices(), 1);
  return lift;
}

// The safe set, ball model: the cells within the radius of a planning path.
SafeSet BallSafeSet(const Trajectories& traj, const SessionPaths& planning_paths) {
  PlanningGrid grid;
  grid.origin = Eigen::Vector2d(-2.4, -1.3);
  grid.cell = 0.04;
  grid.nx = 125;
  grid.ny = 65;
  SafeSet safe;
  safe.embedding = "stisomap";
  safe.model = "ball";
  safe.grid = grid;
  safe.radius = 0.15;
  safe.safe.assign(grid.cells(), 0);
  safe.liftable.assign(grid.cells(), 1);
  int total = 0;
  for (const auto& path : planning_paths.paths) total += static_cast<int>(path.rows());
  safe.demos.points.resize(total, 2);
  int at = 0;
  for (std::size_t s = 0; s < planning_paths.paths.size(); ++s) {
    const auto& path = planning_paths.paths[s];
    safe.demos.points.middleRows(at, path.rows()) = path;
    at += static_cast<int>(path.rows());
    safe.demos.offsets.push_back(at);
    safe.demos.session_ids.push_back(traj.sessions[s].id);
  }
  for (int c = 0; c < grid.cells(); ++c) {
    const Eigen::Vector2d p = grid.Centre(c);
    for (const auto& path : planning_paths.paths) {
      for (Eigen::Index i = 0; i < path.rows() && !safe.safe[c]; i += 2) {
        if ((path.row(i).transpose() - p).norm() < safe.radius) safe.safe[c] = 1;
      }
    }
  }
  return safe;
}

// Labels the safe cells by bands of horizontal distance to the mean goal
// (a corner unreachable) and returns the number of regions.
int BandRegionsByGoalDistance(const SafeSet& safe, const SessionPaths& planning_paths, Regions& r) {
  const PlanningGrid& grid = safe.grid;
  const int sessions = static_cast<int>(planning_paths.paths.size());
  r.embedding = "stisomap";
  r.model = "ball";
  r.grid = grid;
  r.labels.assign(grid.cells(), Regions::kUnsafe);
  r.distance.assign(grid.cells(), std::nan(""));
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();
  r.goal_points.resize(sessions, 2);
  for (int s = 0; s < sessions; ++s) {
    const auto& p = planning_paths.paths[s];
    r.goal_points.row(s) = p.row(p.rows() - 1);
    goal += p.row(p.rows() - 1).transpose() / sessions;
  }
  const double band = 0.5;
  int count = 0;
  for (int c = 0; c < grid.cells(); ++c) {
    if (!safe.safe[c]) continue;
    const Eigen::Vector2d p = grid.Centre(c);
    if (p.x() < -2.05 && p.y() < -0.1) {
      r.labels[c] = Regions::kUnreachable;
      continue;
    }
    const double d = std::abs(goal.x() - p.x());
    r.distance[c] = d;
    r.labels[c] = d < 0.25 ? 0 : 1 + static_cast<int>((d - 0.25) / band);
    count = std::max(count, r.labels[c] + 1);
  }
  return count;
}

// Counts each region's cells and links each region to the next one towards
// the goal through its cells that touch it.
void LinkRegionsTowardsGoal(int count, Regions& r) {
  const PlanningGrid& grid = r.grid;
  r.cell_count.assign(count, 0);
  std::vector<std::vector<std::int64_t>> exits(count);
  for (int c = 0; c < grid.cells(); ++c) {
    const int label = r.labels[c];
    if (label < 0) continue;
    ++r.cell_count[label];
    if (label == 0) continue;
    const int ix = grid.Column(c), iy = grid.Row(c);
    const int neighbours[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
    for (const auto& n : neighbours) {
      if (!grid.Inside(ix + n[0], iy + n[1])) continue;
      if (r.labels[grid.Index(ix + n[0], iy + n[1])] == label - 1) {
        exits[label].push_back(grid.Index(ix + n[0], iy + n[1]));
        break;
      }
    }
  }
  r.boundary_centre = Eigen::MatrixX2d::Constant(count, 2, std::nan(""));
  r.boundary_width.assign(count, 0);
  for (int k = 0; k < count; ++k) {
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    for (auto c : exits[k]) {
      r.exit_cells.push_back(c);
      sum += grid.Centre(static_cast<int>(c));
    }
    r.exit_offsets.push_back(static_cast<std::int64_t>(r.exit_cells.size()));
    if (k > 0) {
      r.successors.push_back(k - 1);
      if (!exits[k].empty()) r.boundary_centre.row(k) = (sum / exits[k].size()).transpose();
      r.boundary_width[k] = grid.cell * exits[k].size();
    }
    r.successor_offsets.push_back(static_cast<std::int64_t>(r.successors.size()));
  }
}

// One outline: the goal region's bounding box.
void OutlineGoalRegion(Regions& r) {
  const PlanningGrid& grid = r.grid;
  double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
  for (int c = 0; c < grid.cells(); ++c) {
    if (r.labels[c] != 0) continue;
    const Eigen::Vector2d p = grid.Centre(c);
    x0 = std::min(x0, p.x() - grid.cell / 2), x1 = std::max(x1, p.x() + grid.cell / 2);
    y0 = std::min(y0, p.y() - grid.cell / 2), y1 = std::max(y1, p.y() + grid.cell / 2);
  }
  r.ring_vertices.resize(4, 2);
  r.ring_vertices << x0, y0, x1, y0, x1, y1, x0, y1;
  r.ring_offsets = {0, 4};
  r.ring_region = {0};
  r.ring_hole = {0};
}

// Regions banded by distance to the goal, each leading to the next.
Regions GoalBandRegions(const SafeSet& safe, const SessionPaths& planning_paths) {
  Regions r;
  const int count = BandRegionsByGoalDistance(safe, planning_paths, r);
  LinkRegionsTowardsGoal(count, r);
  OutlineGoalRegion(r);
  int safe_cells = 0, unreachable = 0;
  for (int c = 0; c < safe.grid.cells(); ++c) {
    safe_cells += safe.safe[c];
    unreachable += r.labels[c] == Regions::kUnreachable ? 1 : 0;
  }
  r.invariants = {{"regions", count},
                  {"safe_cells", safe_cells},
                  {"unreachable_cells", unreachable},
                  {"coverage", 1.0},
                  {"violations", 0}};
  return r;
}

// Residual curves: ST-Isomap lowest, the inexperienced group higher.
Residuals MakeResiduals() {
  Residuals res;
  res.dmax = 8;
  res.groups = {"experienced", "inexperienced"};
  auto curve = [&](double floor, double drop) {
    ResidualCurve c;
    for (int d = 1; d <= res.dmax; ++d) c.r.push_back(floor + (1 - floor) * std::exp(-drop * d));
    c.standard_error.assign(res.dmax, 0.0);
    c.elbow = 2;
    return c;
  };
  const std::map<std::string, double> floors = {{"svd", 0.12}, {"isomap", 0.08}, {"stisomap", 0.02}};
  for (const auto& [m, f] : floors) {
    MethodResidual mr;
    mr.overall = curve(f, 1.4);
    mr.by_group["experienced"] = curve(f * 0.7, 1.8);
    mr.by_group["inexperienced"] = curve(f * 2.2, 1.1);
    res.methods[m] = mr;
  }
  return res;
}

// The lifted plan against the demonstrations.
LiftedPlanFigureData LiftedPlanOf(const Trajectories& traj, const Eigen::MatrixXd& plan_q) {
  LiftedPlanFigureData lifted;
  lifted.channel_names = traj.channel_names;
  lifted.channel_units = traj.channel_units;
  lifted.lower = traj.lower;
  lifted.upper = traj.upper;
  lifted.upper(0) = std::nan("");
  for (const auto& s : traj.sessions) lifted.demonstrations.push_back({s.id, s.time_s, s.q});
  TimedPath plan;
  plan.label = "plan from a demonstration start";
  plan.time_s = Eigen::VectorXd::LinSpaced(kPlanSamples, 0.0, 2.0);
  plan.q = plan_q;
  lifted.plans.push_back(plan);
  return lifted;
}

// Embeddings with an identity point_index; the SVD one carries its mean
// and components.
Embeddings EmbeddingsOf(const SyntheticWorld& w, int samples, const PrincipalAxes& pa) {
  const int channels = static_cast<int>(pa.axes.rows());
  auto method = [&](const SessionPaths& paths) {
    MethodEmbedding e;
    e.coords = Eigen::MatrixXd::Zero(samples, 3);
    int row = 0;
    for (const auto& p : paths.paths) {
      e.coords.block(row, 0, p.rows(), 2) = p;
      row += static_cast<int>(p.rows());
    }
    e.eigenvalues = Eigen::VectorXd::Ones(3);
    for (int i = 0; i < samples; ++i) e.point_index.push_back(i);
    return e;
  };
  Embeddings embeddings;
  embeddings.dmax = 3;
  embeddings.methods["svd"] = method(w.svd_paths);
  embeddings.methods["svd"].mean = pa.mean.transpose();
  Eigen::MatrixXd components = Eigen::MatrixXd::Zero(3, channels);
  components.topRows(2) = pa.axes.transpose();
  embeddings.methods["svd"].components = components;
  embeddings.methods["isomap"] = method(w.isomap_paths);
  embeddings.methods["stisomap"] = method(w.planning_paths);
  return embeddings;
}

// The ST-Isomap correspondences: every third sample of a session to the
// sample at the same progress of the next.
Graphs GraphsOf(const std::vector<int>& offsets, int samples) {
  const int sessions = static_cast<int>(offsets.size()) - 1;
  NeighbourGraph g;
  g.indptr.assign(samples + 1, 0);
  for (int i = 0; i < samples; ++i) g.point_index.push_back(i);
  for (int s = 0; s + 1 < sessions; ++s) {
    const int a = offsets[s], na = offsets[s + 1] - a, b = offsets[s + 1], nb = offsets[s + 2] - b;
    for (int i = 0; i < na; i += 3) g.correspondences.push_back({a + i, b + i * (nb - 1) / (na - 1)});
  }
  Graphs graphs;
  graphs.methods["stisomap"] = g;
  return graphs;
}

// One plan that succeeded from a demonstration start, one refused query.
Plans PlansOf(const SyntheticWorld& w, const Eigen::MatrixXd& plan_q) {
  const Trajectories& traj = w.trajectories;
  Plan plan;
  plan.start_kind = "demonstration";
  plan.start_label = traj.sessions[0].id;
  plan.policy = "refuse";
  plan.outcome = "succeeded";
  plan.planning = w.plan_planning;
  plan.q = plan_q;
  plan.time_s = w.lifted.plans[0].time_s;
  plan.margin = 0.4;
  plan.margin_fraction = 0.12;
  plan.path_length = 3.2;
  plan.duration_s = 2.0;
  Plan refused;
  refused.start_kind = "query";
  refused.start_label = "outside";
  refused.outcome = "refused";
  refused.reason = "the start is outside every region";
  refused.margin = refused.margin_fraction = refused.path_length = std::nan("");
  Plans plans;
  plans.embedding = "stisomap";
  plans.channel_names = traj.channel_names;
  plans.plans = {plan, refused};
  plans.metrics = {{"attempted", 2},
                   {"succeeded", 1},
                   {"refused", 1},
                   {"failed", 0},
                   {"success_rate", 0.5},
                   {"policy", "refuse"},
                   {"margin", {{"plans_mean", 0.4}, {"plans_min", 0.4}, {"demonstrations_mean", 0.3},
                               {"demonstrations_min", 0.1}}},
                   {"path_length", {{"plans_mean", 3.2}, {"demonstrations_mean", 3.5}}},
                   {"demonstration_starts", {{"attempted", 1}, {"succeeded", 1}}},
                   {"random_starts", {{"attempted", 0}, {"succeeded", 0}}},
                   {"length_ratio_to_own_demonstration", {{"median", 0.91}, {"max", 0.91}, {"plans", 1}}},
                   {"max_joint_step", {{"plans", 0.05}, {"demonstrations", 0.06}}},
                   {"joint_limits", "from the robot model"}};
  return plans;
}

// An assessment that ranks the experienced demonstrators (two sessions
// each) above the others.
Assessment AssessmentOf(const Trajectories& traj) {
  const int sessions = static_cast<int>(traj.sessions.size());
  Assessment a;
  a.dmax = 3;
  a.embedding = "stisomap";
  a.levels = {"inexperienced", "experienced"};
  a.positive_label = "experienced";
  a.auc = 1.0;
  a.accuracy = 1.0;
  a.folds = 3;
  a.supervised_auc = 1.0;
  a.score_rule = "score = mean of the standardised, signed features";
  a.feature_names = {"residual", "task_time"};
  a.agreement = {{"residual", true, 0.5, 1.4, std::nan(""), 0.9, 0.8, std::nan("")},
                 {"task_time", true, 0.9, 9.5, std::nan(""), 1.0, 0.9, std::nan("")}};
  a.verdict = "AUC: the combined score's 1.000 is at least as good as the best single feature";
  for (int d = 0; d < (sessions + 1) / 2; ++d) {
    DemonstratorSkill skill;
    skill.demonstrator = "d" + std::to_string(d + 1);
    skill.label = traj.sessions[2 * d].skill;
    for (int s = 2 * d; s < std::min(sessions, 2 * d + 2); ++s) skill.sessions.push_back(traj.sessions[s].id);
    const double level = skill.label == "experienced" ? 0.03 : 0.2;
    skill.residual = {0.4 + level, level * 1.5, level};
    skill.residual_2d = skill.residual[1];
    skill.retained = (skill.residual[1] + skill.residual[2]) / 2;
    skill.spread = level;
    skill.score = -std::log10(level);
    skill.supervised_score = skill.score;
    skill.features = {skill.retained, 3.0 + 10 * level};
    skill.contributions = {skill.score / 2, skill.score / 2};
    skill.level = skill.label;
    a.demonstrators.push_back(skill);
  }
  std::sort(a.demonstrators.begin(), a.demonstrators.end(),
            [](const DemonstratorSkill& x, const DemonstratorSkill& y) { return x.score > y.score; });
  for (std::size_t i = 0; i < a.demonstrators.size(); ++i) a.demonstrators[i].rank = static_cast<int>(i + 1);
  a.summary = "assessed demonstrators";
  return a;
}

}  // namespace

SyntheticWorld MakeSyntheticWorld(int sessions, int channels, unsigned seed) {
  SyntheticWorld w;
  w.trajectories = MakeDemonstrations(sessions, channels, seed);
  const Trajectories& traj = w.trajectories;
  const Eigen::MatrixXd stacked = traj.Stacked();
  const PrincipalAxes pa = PrincipalAxesOf(stacked);
  AddSessionPaths(traj, (stacked.rowwise() - pa.mean) * pa.axes, w);
  w.links = CorrespondenceLinks(w.svd_paths);
  const Eigen::MatrixXd plan_q = MakeMeanPlan(traj, w);
  w.plan_svd = (plan_q.rowwise() - pa.mean) * pa.axes;
  w.lift = GridTriangulation(traj);
  w.safeset = BallSafeSet(traj, w.planning_paths);
  w.regions = GoalBandRegions(w.safeset, w.planning_paths);
  w.residuals = MakeResiduals();
  w.lifted = LiftedPlanOf(traj, plan_q);
  // The same as artifacts.
  const int samples = static_cast<int>(stacked.rows());
  w.embeddings = EmbeddingsOf(w, samples, pa);
  w.graphs = GraphsOf(traj.SessionOffsets(), samples);
  w.plans = PlansOf(w, plan_q);
  w.assessment = AssessmentOf(traj);
  return w;
}

ReportInputs ReportInputsOf(const SyntheticWorld& w) {
  ReportInputs in;
  in.trajectories = &w.trajectories;
  in.graphs = &w.graphs;
  in.embeddings = &w.embeddings;
  in.residuals = &w.residuals;
  in.assessment = &w.assessment;
  in.lift = &w.lift;
  in.safeset = &w.safeset;
  in.regions = &w.regions;
  in.plans = &w.plans;
  return in;
}

}  // namespace demoplan
