// On the embedded default dataset, ST-Isomap loses less than Isomap at two
// dimensions (the paper's figure 8).
#include <gtest/gtest.h>

#include "stages/denoise/denoise.h"
#include "stages/embed/embed.h"
#include "stages/ingest/ingest.h"
#include "stages/neighbours/neighbours.h"
#include "stages/residual/residual.h"

namespace demoplan {
namespace {

TEST(DefaultDataset, StIsomapResidualVarianceAtTwoDimensionsIsBelowIsomaps) {
  const Trajectories raw =
      IngestDataset(std::string(DEMOPLAN_SOURCE_DIR) + "/datasets/wam-touch3", IngestOptions{},
                    SilentReporter());
  const Trajectories clean = Denoise(raw, DenoiseOptions{}, SilentReporter());
  const Graphs graphs = BuildGraphs(clean, NeighboursOptions{}, SilentReporter());
  const Embeddings embeddings = RunEmbed(clean, graphs, EmbedOptions{}, SilentReporter());
  const Residuals residuals =
      RunResidual(clean, graphs, embeddings, ResidualOptions{}, SilentReporter());
  const double st = residuals.methods.at("stisomap").overall.r[1];
  const double iso = residuals.methods.at("isomap").overall.r[1];
  EXPECT_LT(st, iso) << residuals.summary;
  RecordProperty("summary", residuals.summary);
  std::printf("%s\n", residuals.summary.c_str());
}

}  // namespace
}  // namespace demoplan
