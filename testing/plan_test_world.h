#ifndef DEMOPLAN_TESTING_PLAN_TEST_WORLD_H_
#define DEMOPLAN_TESTING_PLAN_TEST_WORLD_H_

// A small synthetic world for the plan tests (and the `demoplan plan`
// command-line test): converging demonstrations on a curved sheet in 7-D,
// its lift map, a ball-model safe set and the regions decomposed from it.
#include <cmath>
#include <string>

#include "schemas/embedding.h"
#include "schemas/liftmap.h"
#include "schemas/regions.h"
#include "schemas/safeset.h"
#include "schemas/trajectories.h"
#include "stages/lift/lift.h"
#include "stages/regions/regions.h"

namespace demoplan {
namespace plan_test {

inline constexpr int kChannels = 7;

// A curved 2-D sheet in 7-D: the configuration at planning point (x, y).
inline Eigen::VectorXd Sheet(double x, double y) {
  Eigen::VectorXd q(kChannels);
  q << x, y, 0.3 * x * x, 0.2 * std::sin(2.0 * y), 0.5 * x - 0.1 * y, 0.1 * x * y,
      0.05 * std::cos(x);
  return q;
}

// Demonstrations that start spread along the bottom (y = -1) and converge
// on a goal at (0, 1), each 120 samples at 100 Hz; planning coordinates are
// (x, y) and configurations the sheet above them.
struct World {
  Embeddings embeddings;
  Trajectories trajectories;
  LiftMapData lift;
  SafeSet safe_set;
  Regions regions;
};

inline World MakeWorld() {
  World w;
  const int sessions = 8, samples = 120;
  Eigen::MatrixXd coords(sessions * samples, 2);
  for (int c = 0; c < kChannels; ++c) {
    w.trajectories.channel_names.push_back("j" + std::to_string(c + 1));
    w.trajectories.channel_units.push_back("rad");
  }
  w.trajectories.dataset_name = "converging";
  for (int s = 0; s < sessions; ++s) {
    Session session;
    session.id = "s" + std::to_string(s + 1);
    session.demonstrator = "d1";
    session.time_s = Eigen::VectorXd::LinSpaced(samples, 0.0, 0.01 * (samples - 1));
    session.q.resize(samples, kChannels);
    const double x_start = -0.8 + 1.6 * s / (sessions - 1);
    for (int i = 0; i < samples; ++i) {
      const double t = double(i) / (samples - 1);
      const double y = -1.0 + 2.0 * t;
      const double x = x_start * (1.0 - t) * (1.0 - t) + 0.1 * std::sin(3.0 * t) * (1.0 - t);
      coords.row(s * samples + i) << x, y;
      session.q.row(i) = Sheet(x, y).transpose();
    }
    w.trajectories.sessions.push_back(session);
  }
  const Eigen::MatrixXd all = w.trajectories.Stacked();
  w.trajectories.lower = all.colwise().minCoeff().transpose().array() - 0.5;
  w.trajectories.upper = all.colwise().maxCoeff().transpose().array() + 0.5;
  w.trajectories.velocity_limit = Eigen::VectorXd::Constant(kChannels, 2.0);

  MethodEmbedding m;
  m.coords = coords;
  m.eigenvalues = Eigen::VectorXd::Ones(2);
  for (Eigen::Index i = 0; i < coords.rows(); ++i) m.point_index.push_back(i);
  w.embeddings.dmax = 2;
  w.embeddings.methods["stisomap"] = m;

  w.lift = BuildLiftMap(w.embeddings, w.trajectories, nullptr, {}, SilentReporter());
  const LiftMap lift(w.lift);

  // Ball model by hand: cells within the radius of a demonstration point
  // whose centre lifts.
  SafeSet& safe = w.safe_set;
  safe.embedding = "stisomap";
  safe.model = "ball";
  safe.radius = 0.12;
  safe.grid.cell = 0.02;
  safe.grid.origin = Eigen::Vector2d(-1.2, -1.2);
  safe.grid.nx = 120;
  safe.grid.ny = 120;
  safe.safe.assign(safe.grid.cells(), 0);
  safe.liftable.assign(safe.grid.cells(), 0);
  for (int cell = 0; cell < safe.grid.cells(); ++cell) {
    const Eigen::Vector2d c = safe.grid.Centre(cell);
    safe.liftable[cell] = lift.Lift(c).has_value() ? 1 : 0;
    if (!safe.liftable[cell]) continue;
    for (Eigen::Index i = 0; i < coords.rows(); ++i) {
      if ((coords.row(i).transpose() - c).norm() <= safe.radius) {
        safe.safe[cell] = 1;
        break;
      }
    }
  }
  for (int s = 0; s < sessions; ++s) {
    safe.demos.session_ids.push_back(w.trajectories.sessions[s].id);
    safe.demos.offsets.push_back((s + 1) * samples);
  }
  safe.demos.points = coords;
  w.regions = DecomposeRegions(safe, RegionsOptions{}, SilentReporter());
  return w;
}

}  // namespace plan_test
}  // namespace demoplan

#endif  // DEMOPLAN_TESTING_PLAN_TEST_WORLD_H_
