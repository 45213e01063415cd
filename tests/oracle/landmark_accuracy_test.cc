// Landmark MDS against exact classical MDS at N = 10,000 (docs/design.md §6:
// residual variance within 0.01).
#include <cmath>

#include <gtest/gtest.h>

#include "stages/embed/embed.h"
#include "stages/neighbours/neighbours.h"
#include "stages/residual/residual.h"
#include "testing/manifolds.h"

namespace demoplan {
namespace {

TEST(LandmarkAccuracy, ResidualVarianceWithinOneHundredthOfExactAtTenThousandPoints) {
  const Eigen::MatrixXd x = manifolds::SwissRoll7(10'000, 2026);
  NeighboursOptions no;
  no.k = 10;
  const NeighbourGraph graph = BuildSpatialGraph(x, no, SilentReporter());
  EmbedOptions exact;
  exact.dims = 3;
  exact.landmarks = 0;
  EmbedOptions landmark = exact;
  landmark.landmarks = EmbedOptions{}.auto_landmarks;
  const MethodEmbedding e = EmbedGraph(graph, exact, SilentReporter());
  const MethodEmbedding l = EmbedGraph(graph, landmark, SilentReporter());
  ASSERT_EQ(e.info["mode"], "exact");
  ASSERT_EQ(l.info["mode"], "landmark");
  // The same seeded pairs for both.
  ResidualOptions ro;
  ro.sources = 200;
  const ResidualCurve re = GraphResidualVariance(graph, e, ro, SilentReporter());
  const ResidualCurve rl = GraphResidualVariance(graph, l, ro, SilentReporter());
  ASSERT_TRUE(re.sampled);
  for (int d = 0; d < 3; ++d) {
    EXPECT_LT(std::abs(re.r[d] - rl.r[d]), 0.01)
        << "d = " << d + 1 << ": exact " << re.r[d] << ", landmark " << rl.r[d];
  }
}

}  // namespace
}  // namespace demoplan
