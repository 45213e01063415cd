#ifndef DEMOPLAN_TESTING_SYNTHETIC_WORLD_H_
#define DEMOPLAN_TESTING_SYNTHETIC_WORLD_H_

#include <vector>

#include "reports/figures.h"
#include "reports/report.h"
#include "schemas/assessment.h"
#include "schemas/embedding.h"
#include "schemas/graph.h"
#include "schemas/liftmap.h"
#include "schemas/plans.h"
#include "schemas/regions.h"
#include "schemas/residual.h"
#include "schemas/safeset.h"
#include "schemas/trajectories.h"

namespace demoplan {

// A small made-up run for the report's tests: demonstrations in a 7-D joint
// space, their 2-D spaces, a grid triangulation, a safe set, regions banded
// by distance to the goal, residual curves and a lifted plan. The shapes
// are plausible, not computed by the real stages.
struct SyntheticWorld {
  Trajectories trajectories;
  SessionPaths svd_paths, isomap_paths, planning_paths;
  std::vector<plot::Segment> links;  // in SVD coordinates
  Eigen::MatrixX2d plan_svd, plan_planning;
  LiftMapData lift;
  SafeSet safeset;
  Regions regions;
  Residuals residuals;
  LiftedPlanFigureData lifted;
  // The same as the artifacts the report stage reads.
  Embeddings embeddings;
  Graphs graphs;
  Plans plans;
  Assessment assessment;
};

SyntheticWorld MakeSyntheticWorld(int sessions, int channels, unsigned seed = 1);

// The report stage's inputs pointing into `world` (no provenance).
ReportInputs ReportInputsOf(const SyntheticWorld& world);

}  // namespace demoplan

#endif  // DEMOPLAN_TESTING_SYNTHETIC_WORLD_H_
