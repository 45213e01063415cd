#include "reports/figures.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "reports/synthetic_world.h"

namespace demoplan {
namespace {

void Save(const std::string& name, const cv::Mat& image) {
  const char* dir = std::getenv("DEMOPLAN_FIGURE_DIR");
  const std::string path = std::string(dir != nullptr ? dir : testing::TempDir().c_str()) + "/" + name;
  const auto png = plot::EncodePng(image);
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
}

// A figure is readable when it is of a sensible size and has ink (text,
// axes, data) spread over it rather than in one corner.
void ExpectReadable(const cv::Mat& image, int min_width, int min_height) {
  ASSERT_EQ(image.type(), CV_8UC3);
  EXPECT_GE(image.cols, min_width);
  EXPECT_GE(image.rows, min_height);
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  const cv::Mat ink = grey < 200;
  for (int qy = 0; qy < 2; ++qy) {
    for (int qx = 0; qx < 2; ++qx) {
      const cv::Rect quarter(qx * image.cols / 2, qy * image.rows / 2, image.cols / 2, image.rows / 2);
      EXPECT_GT(cv::countNonZero(ink(quarter)), 200) << "quarter " << qx << "," << qy;
    }
  }
}

TEST(Figures, ProjectionShowsSessionsLinksAndPlan) {
  const SyntheticWorld world = MakeSyntheticWorld(6, 7);
  ProjectionFigureData data;
  data.sessions = world.svd_paths;
  data.links = world.links;
  data.plans = {{"plan", world.plan_svd}};
  const cv::Mat image = ProjectionFigure(data);
  ExpectReadable(image, 800, 400);
  Save("fig4_projection.png", image);
}

TEST(Figures, EmbeddingsSideBySide) {
  const SyntheticWorld world = MakeSyntheticWorld(6, 7);
  std::vector<EmbeddingPanel> panels = {{"SVD", world.svd_paths},
                                        {"Isomap", world.isomap_paths},
                                        {"ST-Isomap", world.planning_paths}};
  const cv::Mat image = EmbeddingsFigure(panels, world.svd_paths.labels);
  ExpectReadable(image, 1200, 450);
  Save("fig5_embeddings.png", image);
}

TEST(Figures, TriangulationDrawsEveryEdge) {
  const SyntheticWorld world = MakeSyntheticWorld(6, 7);
  const cv::Mat image = TriangulationFigure(world.lift, world.planning_paths, "Delaunay triangulation");
  ExpectReadable(image, 800, 400);
  Save("fig6_triangulation.png", image);
}

TEST(Figures, RegionsWithGoalExitsAndWaypoints) {
  const SyntheticWorld world = MakeSyntheticWorld(6, 7);
  RegionsFigureData data;
  data.regions = &world.regions;
  data.safeset = &world.safeset;
  data.sessions = world.planning_paths;
  data.plans = {{"plan", world.plan_planning}};
  const cv::Mat image = RegionsFigure(data);
  ExpectReadable(image, 800, 400);
  Save("fig7_regions.png", image);
}

TEST(Figures, ResidualVariancePanelPerGroup) {
  const SyntheticWorld world = MakeSyntheticWorld(6, 7);
  const cv::Mat image = ResidualFigure(world.residuals);
  ExpectReadable(image, 1000, 400);
  Save("fig8_residual.png", image);
}

TEST(Figures, LiftedPlanPerJointWithLimits) {
  const SyntheticWorld world = MakeSyntheticWorld(6, 7);
  const cv::Mat image = LiftedPlanFigure(world.lifted);
  ExpectReadable(image, 1000, 800);
  Save("lifted_plan.png", image);
  // Against its own demonstration: that one in its colour, the others grey.
  LiftedPlanFigureData own = world.lifted;
  own.own_demonstration = {2};
  const cv::Mat against_own = LiftedPlanFigure(own);
  ExpectReadable(against_own, 1000, 800);
  const auto count = [](const cv::Mat& m, plot::Color c) {
    cv::Mat mask;
    cv::inRange(m, cv::Scalar(c.b, c.g, c.r), cv::Scalar(c.b, c.g, c.r), mask);
    return cv::countNonZero(mask);
  };
  EXPECT_GT(count(against_own, plot::Palette(2)), 200);  // drawn at full colour, 2 px wide
  // Without it every demonstration is lightened: the full colour is rare.
  EXPECT_LT(4 * count(image, plot::Palette(2)), count(against_own, plot::Palette(2)));
  Save("lifted_plan_own.png", against_own);
}

TEST(Figures, AssessmentCurvesAndScores) {
  std::vector<DemonstratorCurve> demonstrators;
  for (int i = 0; i < 6; ++i) {
    DemonstratorCurve d;
    d.demonstrator = "demonstrator-" + std::to_string(i + 1);
    d.label = i < 3 ? "experienced" : "inexperienced";
    const double level = i < 3 ? 0.04 + 0.01 * i : 0.15 + 0.03 * i;
    for (int k = 1; k <= 8; ++k) d.residual.push_back(level + 0.5 * std::exp(-1.5 * k));
    d.score = -std::log10(level);
    demonstrators.push_back(d);
  }
  const cv::Mat image = AssessmentFigure(demonstrators);
  ExpectReadable(image, 900, 400);
  Save("assessment.png", image);
}

TEST(Figures, AssessmentFeaturesAgainstTheirLevels) {
  AssessmentFeaturesData data;
  data.levels = {"novice", "intermediate", "expert"};
  for (int d = 0; d < 9; ++d) data.labels.push_back(data.levels[d % 3]);
  data.labels.push_back("");  // one demonstrator without a label: not drawn
  for (int f = 0; f < 6; ++f) {
    FeaturePanel panel{"feature " + std::to_string(f) + ", AUC 0.9" + std::to_string(f), {}};
    for (int d = 0; d < 10; ++d) panel.values.push_back(d % 3 + 0.1 * f + (d == 4 ? std::nan("") : 0.0));
    data.panels.push_back(panel);
  }
  const cv::Mat image = AssessmentFeaturesFigure(data);
  ExpectReadable(image, 900, 500);
  Save("assessment_features.png", image);
  // Without levels the rows are the labels.
  data.levels.clear();
  ExpectReadable(AssessmentFeaturesFigure(data), 900, 500);
}

TEST(Figures, AllFiguresRenderToNonTrivialImages) {
  const SyntheticWorld world = MakeSyntheticWorld(6, 7);
  ProjectionFigureData projection;
  projection.sessions = world.svd_paths;
  projection.links = world.links;
  RegionsFigureData regions;
  regions.regions = &world.regions;
  regions.sessions = world.planning_paths;
  std::vector<EmbeddingPanel> panels = {{"SVD", world.svd_paths},
                                        {"Isomap", world.isomap_paths},
                                        {"ST-Isomap", world.planning_paths}};
  std::size_t bytes = 0;
  bytes += plot::EncodePng(ProjectionFigure(projection)).size();
  bytes += plot::EncodePng(EmbeddingsFigure(panels, world.svd_paths.labels)).size();
  bytes += plot::EncodePng(TriangulationFigure(world.lift, world.planning_paths, "t")).size();
  bytes += plot::EncodePng(RegionsFigure(regions)).size();
  bytes += plot::EncodePng(ResidualFigure(world.residuals)).size();
  bytes += plot::EncodePng(LiftedPlanFigure(world.lifted)).size();
  EXPECT_GT(bytes, 100'000u);
}

}  // namespace
}  // namespace demoplan
