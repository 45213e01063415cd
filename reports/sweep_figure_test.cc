#include "reports/sweep_figure.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "testing/figure_testing.h"

namespace demoplan {
namespace {

nlohmann::json SummaryWith(double r2, double se) {
  nlohmann::json s;
  for (const char* m : {"svd", "isomap", "stisomap"}) {
    s["residual_variance"][m] = {0.5, r2, r2 / 2};
    s["residual_variance_stderr"][m] = {0.0, se, 0.0};
  }
  return s;
}

// Two datasets x three values of k, given out of order.
std::vector<SweepPoint> KSweep() {
  std::vector<SweepPoint> points;
  for (const std::string dataset : {"planar-slot", "wam-touch3"}) {
    for (const int k : {10, 6, 8}) {
      points.push_back({dataset, {{"neighbours.k", k}, {"planning.embedding", "stisomap"}},
                        SummaryWith(0.01 * k + (dataset == "wam-touch3" ? 0.1 : 0.0), 0.002)});
    }
  }
  return points;
}

TEST(SweepFigure, SeriesPerDatasetInTheOrderOfTheSweptValue) {
  const SweepFigureData data = SweepFigureDataOf(KSweep());
  EXPECT_EQ(data.parameter, "neighbours.k");  // the one that varies
  EXPECT_TRUE(data.categories.empty());
  ASSERT_EQ(data.series.size(), 2u);
  EXPECT_EQ(data.series[1].label, "wam-touch3, planning.embedding = stisomap");
  EXPECT_EQ(data.series[0].x, (std::vector<double>{6, 8, 10}));
  EXPECT_NEAR(data.series[1].r2.at("isomap")[2], 0.2, 1e-12);
  EXPECT_NEAR(data.series[0].stderr_r2.at("svd")[0], 0.002, 1e-12);
}

TEST(SweepFigure, TextValuesBecomeCategories) {
  std::vector<SweepPoint> points;
  for (const std::string e : {"stisomap", "isomap"}) points.push_back({"d", {{"planning.embedding", e}}, SummaryWith(0.1, 0)});
  const SweepFigureData data = SweepFigureDataOf(points);
  EXPECT_EQ(data.categories, (std::vector<std::string>{"stisomap", "isomap"}));
  EXPECT_EQ(data.series.at(0).x, (std::vector<double>{0, 1}));
  const plot::Rendered figure = SweepFigure(data);
  testing_figures::ExpectSvgOfSize(figure);
}

TEST(SweepFigure, DrawsEveryDatasetInEveryPanelAsPngAndSvg) {
  const plot::Rendered figure = SweepFigure(SweepFigureDataOf(KSweep()));
  testing_figures::Save("sweep_residual_variance", figure);
  testing_figures::ExpectSvgOfSize(figure);
  const cv::Mat image = testing_figures::Decode(figure);
  ASSERT_EQ(image.cols, figure.width);
  // Each of the three panels holds both datasets' colours.
  for (int panel = 0; panel < 3; ++panel) {
    const cv::Mat area = image(cv::Rect(panel * image.cols / 3, 40, image.cols / 3, image.rows - 120));
    for (int series = 0; series < 2; ++series) {
      const plot::Color c = plot::Palette(series);
      cv::Mat mask;
      cv::inRange(area, cv::Scalar(c.b - 8, c.g - 8, c.r - 8), cv::Scalar(c.b + 8, c.g + 8, c.r + 8), mask);
      EXPECT_GT(cv::countNonZero(mask), 100) << "panel " << panel << ", series " << series;
    }
  }
  // The same sweep gives the same bytes.
  EXPECT_EQ(SweepFigure(SweepFigureDataOf(KSweep())).svg, figure.svg);
}

}  // namespace
}  // namespace demoplan
