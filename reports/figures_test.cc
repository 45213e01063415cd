#include "reports/figures.h"

#include <cmath>
#include <random>
#include <set>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "testing/figure_testing.h"
#include "testing/synthetic_world.h"

namespace demoplan {
namespace {

using testing_figures::Decode;
using testing_figures::GlyphUses;

void Save(const std::string& name, const plot::Rendered& figure) {
  testing_figures::Save(name.substr(0, name.rfind('.')), figure);
}

// A figure is readable when it is of a sensible size, has ink (text, axes,
// data) spread over it rather than in one corner, and its SVG is a
// document of the same size with text in it.
void ExpectReadable(const plot::Rendered& figure, int min_width, int min_height) {
  const cv::Mat image = Decode(figure);
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.cols, figure.width);
  EXPECT_EQ(image.rows, figure.height);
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
  testing_figures::ExpectSvgOfSize(figure);
  EXPECT_GT(GlyphUses(figure.svg), 30);
}

// Pixels of exactly this colour.
int PixelsOf(const cv::Mat& m, plot::Color c, int tolerance = 0) {
  cv::Mat mask;
  cv::inRange(m, cv::Scalar(c.b - tolerance, c.g - tolerance, c.r - tolerance),
              cv::Scalar(c.b + tolerance, c.g + tolerance, c.r + tolerance), mask);
  return cv::countNonZero(mask);
}

TEST(Figures, ProjectionShowsSessionsLinksAndPlan) {
  const SyntheticWorld world = MakeSyntheticWorld(6, 7);
  ProjectionFigureData data;
  data.sessions = world.svd_paths;
  data.links = world.links;
  data.plans = {{"plan", world.plan_svd}};
  const plot::Rendered image = ProjectionFigure(data);
  ExpectReadable(image, 800, 400);
  Save("fig4_projection.png", image);
}

TEST(Figures, EmbeddingsSideBySide) {
  const SyntheticWorld world = MakeSyntheticWorld(6, 7);
  std::vector<EmbeddingPanel> panels = {{"SVD", world.svd_paths},
                                        {"Isomap", world.isomap_paths},
                                        {"ST-Isomap", world.planning_paths}};
  const plot::Rendered image = EmbeddingsFigure(panels, world.svd_paths.labels);
  ExpectReadable(image, 1200, 450);
  Save("fig5_embeddings.png", image);
}

TEST(Figures, TriangulationDrawsEveryEdge) {
  const SyntheticWorld world = MakeSyntheticWorld(6, 7);
  const plot::Rendered image = TriangulationFigure(world.lift, world.planning_paths, "Delaunay triangulation");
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
  const plot::Rendered image = RegionsFigure(data);
  ExpectReadable(image, 800, 400);
  Save("fig7_regions.png", image);
}

TEST(Figures, ResidualVariancePanelPerGroup) {
  const SyntheticWorld world = MakeSyntheticWorld(6, 7);
  const plot::Rendered image = ResidualFigure(world.residuals);
  ExpectReadable(image, 1000, 400);
  Save("fig8_residual.png", image);
}

TEST(Figures, LiftedPlanPerJointWithLimits) {
  const SyntheticWorld world = MakeSyntheticWorld(6, 7);
  const plot::Rendered image = LiftedPlanFigure(world.lifted);
  ExpectReadable(image, 1000, 800);
  Save("lifted_plan.png", image);
  // Against its own demonstration: that one in its colour, the others grey.
  LiftedPlanFigureData own = world.lifted;
  own.own_demonstration = {2};
  const plot::Rendered against_own = LiftedPlanFigure(own);
  ExpectReadable(against_own, 1000, 800);
  const auto count = [](const plot::Rendered& r, plot::Color c) { return PixelsOf(Decode(r), c); };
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
  const plot::Rendered image = AssessmentFigure(demonstrators);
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
  const plot::Rendered image = AssessmentFeaturesFigure(data);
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
  for (const plot::Rendered& r :
       {ProjectionFigure(projection), EmbeddingsFigure(panels, world.svd_paths.labels),
        TriangulationFigure(world.lift, world.planning_paths, "t"), RegionsFigure(regions),
        ResidualFigure(world.residuals), LiftedPlanFigure(world.lifted)}) {
    bytes += r.png.size();
    testing_figures::ExpectSvgOfSize(r);
  }
  EXPECT_GT(bytes, 100'000u);
}

// Every planned path in its own colour, in the planning space and in the
// lifted-plan figure.
TEST(Figures, EveryPlannedPathHasItsOwnColour) {
  const SyntheticWorld world = MakeSyntheticWorld(6, 7);
  RegionsFigureData data;
  data.regions = &world.regions;
  data.sessions = world.planning_paths;
  LiftedPlanFigureData lifted = world.lifted;
  lifted.plans.clear();
  for (int i = 0; i < 3; ++i) {
    Eigen::MatrixX2d shifted = world.plan_planning;
    shifted.col(1).array() += 0.04 * i;
    data.plans.push_back({"plan " + std::to_string(i), shifted});
    TimedPath p = world.lifted.plans.front();
    p.q.array() += 0.1 * i;
    p.label = "plan " + std::to_string(i);
    lifted.plans.push_back(p);
  }
  const cv::Mat regions = Decode(RegionsFigure(data)), joints = Decode(LiftedPlanFigure(lifted));
  for (int i = 0; i < 3; ++i) {
    const plot::Color c = PlanStyle(i).color;
    EXPECT_GT(PixelsOf(regions, c, 6), 40) << "plan " << i << " in the planning space";
    EXPECT_GT(PixelsOf(joints, c, 6), 200) << "plan " << i << " per joint";
    for (int j = 0; j < i; ++j) {
      const plot::Color o = PlanStyle(j).color;
      EXPECT_GT(std::abs(c.r - o.r) + std::abs(c.g - o.g) + std::abs(c.b - o.b), 120) << i << " vs " << j;
      EXPECT_NE(PlanStyle(i).marker, PlanStyle(j).marker);
    }
  }
}

// Region numbers lie inside their own region and no two label boxes
// overlap, on crowded grids too (many narrow bands).
TEST(Figures, RegionNumbersDoNotCollide) {
  for (const double pixels_per_unit : {2000.0, 600.0, 150.0}) {
    const SyntheticWorld world = MakeSyntheticWorld(6, 7);
    int left_out = -1;
    const auto numbers = PlaceRegionNumbers(world.regions, pixels_per_unit, &left_out);
    ASSERT_GE(left_out, 0);
    std::set<int> with_cells;
    for (const auto label : world.regions.labels) {
      if (label >= 0) with_cells.insert(label);
    }
    EXPECT_EQ(static_cast<int>(numbers.size()) + left_out, static_cast<int>(with_cells.size()));
    for (std::size_t a = 0; a < numbers.size(); ++a) {
      const PlanningGrid& g = world.regions.grid;
      const int ix = static_cast<int>(std::floor((numbers[a].at.x() - g.origin.x()) / g.cell));
      const int iy = static_cast<int>(std::floor((numbers[a].at.y() - g.origin.y()) / g.cell));
      EXPECT_EQ(world.regions.labels[g.Index(ix, iy)], numbers[a].region);
      for (std::size_t b = 0; b < a; ++b) {
        const bool overlap =
            std::abs(numbers[a].at.x() - numbers[b].at.x()) < numbers[a].half_width + numbers[b].half_width &&
            std::abs(numbers[a].at.y() - numbers[b].at.y()) < numbers[a].half_height + numbers[b].half_height;
        EXPECT_FALSE(overlap) << numbers[a].text << " and " << numbers[b].text << " at " << pixels_per_unit << " px/unit";
      }
    }
    if (pixels_per_unit >= 2000) EXPECT_EQ(left_out, 0);
  }
}

// The legend names the waypoint rule the regions were built with.
TEST(Figures, RegionsLegendNamesTheWaypointPolicy) {
  SyntheticWorld world = MakeSyntheticWorld(6, 7);
  RegionsFigureData data;
  data.regions = &world.regions;
  world.regions.waypoint_policy = "centre";
  const int centre = GlyphUses(RegionsFigure(data).svg);
  world.regions.waypoint_policy = "compromise";
  const int compromise = GlyphUses(RegionsFigure(data).svg);
  EXPECT_EQ(compromise - centre, 4);  // "compromise" has 4 letters more than "centre"
}

// Figure 8's error bars: +-2 standard errors drawn as vertical bars in the
// method's colour, as long as the errors say.
TEST(Figures, ResidualErrorBarsFollowTheStandardErrors) {
  SyntheticWorld world = MakeSyntheticWorld(6, 7);
  Residuals exact = world.residuals, sampled = world.residuals;
  for (auto& [m, res] : exact.methods) res.overall.standard_error.assign(res.overall.r.size(), 0.0);
  for (auto& [m, res] : sampled.methods) {
    res.overall.standard_error.assign(res.overall.r.size(), m == "stisomap" ? 0.02 : 0.0);
    res.overall.sampled = m == "stisomap";
  }
  const plot::Rendered without = ResidualFigure(exact), with = ResidualFigure(sampled);
  Save("fig8_error_bars.png", with);
  const plot::Color green = MethodStyle("stisomap").color;
  // In the first panel (all demonstrations): bars of 8 points x 0.08 in R
  // add visible ink of the method's colour.
  const cv::Rect first(0, 0, with.width / 3, with.height);
  const int before = PixelsOf(Decode(without)(first), green, 10), after = PixelsOf(Decode(with)(first), green, 10);
  EXPECT_GT(after, before + 60) << before << " -> " << after;
  // The panel whose curve has no errors changes only as much as the legend
  // below, one entry longer, shrinks it.
  const cv::Rect last(2 * with.width / 3, 0, with.width / 3, with.height - 60);
  const int unchanged = PixelsOf(Decode(without)(last), green, 10);
  EXPECT_NEAR(PixelsOf(Decode(with)(last), green, 10), unchanged, 0.05 * unchanged);
  // And the legend says what the bars are: one entry more.
  EXPECT_GT(GlyphUses(with.svg), GlyphUses(without.svg) + 20);
}

}  // namespace
}  // namespace demoplan
