#include "reports/plot.h"

#include <cmath>
#include <cstdlib>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace demoplan::plot {
namespace {

// Where a test may leave its picture for a person to look at.
std::string OutputPath(const std::string& name) {
  const char* dir = std::getenv("DEMOPLAN_FIGURE_DIR");
  return std::string(dir != nullptr ? dir : testing::TempDir().c_str()) + "/" + name;
}

int DarkPixels(const cv::Mat& image, cv::Rect roi) {
  cv::Mat grey;
  cv::cvtColor(image(roi), grey, cv::COLOR_BGR2GRAY);
  return cv::countNonZero(grey < 128);
}

TEST(NiceTicks, StepsAreOneTwoOrFiveTimesAPowerOfTen) {
  const auto ticks = NiceTicks(0.03, 0.97, 5);
  ASSERT_GE(ticks.size(), 4u);
  EXPECT_DOUBLE_EQ(ticks.front(), 0.2);
  EXPECT_NEAR(ticks[1] - ticks[0], 0.2, 1e-12);
  EXPECT_LE(ticks.back(), 0.97);

  const auto wide = NiceTicks(-1234, 5678, 6);
  EXPECT_NEAR(wide[1] - wide[0], 1000, 1e-9);
  EXPECT_DOUBLE_EQ(wide.front(), -1000);
}

TEST(NiceTicks, IntegerAxesGetWholeSteps) {
  const auto ticks = NiceTicks(0.6, 3.4, 8, true);
  EXPECT_EQ(ticks, (std::vector<double>{1, 2, 3}));
}

TEST(NiceTicks, ZeroIsPrintedWithoutSign) {
  const auto ticks = NiceTicks(-0.3, 0.3, 4);
  const auto labels = TickLabels(ticks);
  EXPECT_NE(std::find(labels.begin(), labels.end(), "0.0"), labels.end());
  EXPECT_EQ(std::find(labels.begin(), labels.end(), "-0.0"), labels.end());
}

TEST(TickLabels, DecimalsFollowTheStep) {
  EXPECT_EQ(TickLabels({0, 0.25 * 2, 1.0}), (std::vector<std::string>{"0.0", "0.5", "1.0"}));
  EXPECT_EQ(TickLabels({0, 0.02, 0.04}), (std::vector<std::string>{"0.00", "0.02", "0.04"}));
  EXPECT_EQ(TickLabels({0, 200, 400}), (std::vector<std::string>{"0", "200", "400"}));
}

TEST(Figure, RendersAtItsSizeWithInkInEveryPanel) {
  Figure figure(900, 420, 1, 2);
  figure.SetTitle("Two panels");
  for (int c = 0; c < 2; ++c) {
    Axes& ax = figure.At(0, c);
    std::vector<double> xs, ys;
    for (int i = 0; i <= 50; ++i) {
      xs.push_back(i / 10.0);
      ys.push_back(std::sin(i / 10.0 + c));
    }
    ax.Plot(xs, ys, LineStyle(Palette(c), 2.0), "sin");
    ax.Scatter(xs, ys, MarkerStyle(Palette(c + 2), Marker::kSquare, 5), "samples");
    ax.SetXLabel("time (s)");
    ax.SetYLabel("angle (rad)");
    ax.SetTitle(c == 0 ? "left" : "right");
  }
  const cv::Mat image = figure.Render();
  ASSERT_EQ(image.cols, 900);
  ASSERT_EQ(image.rows, 420);
  EXPECT_EQ(image.type(), CV_8UC3);
  EXPECT_GT(DarkPixels(image, cv::Rect(0, 0, 450, 420)), 500);
  EXPECT_GT(DarkPixels(image, cv::Rect(450, 0, 450, 420)), 500);
  const auto png = EncodePng(image);
  std::ofstream(OutputPath("plot_two_panels.png"), std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  const cv::Mat decoded = cv::imdecode(png, cv::IMREAD_COLOR);
  ASSERT_FALSE(decoded.empty());
  EXPECT_EQ(cv::norm(decoded, image, cv::NORM_INF), 0);
}

TEST(Figure, EqualAspectKeepsACircleRound) {
  Figure figure(700, 400);
  Axes& ax = figure.At(0);
  std::vector<double> xs, ys;
  for (int i = 0; i <= 200; ++i) {
    xs.push_back(std::cos(i * 2 * M_PI / 200));
    ys.push_back(std::sin(i * 2 * M_PI / 200));
  }
  ax.Plot(xs, ys, LineStyle({255, 0, 0}, 2));
  ax.SetEqualAspect(true);
  ax.HideLegend();
  const cv::Mat image = figure.Render();
  // The bounding box of the red ring is square.
  std::vector<cv::Mat> channels;
  cv::split(image, channels);
  cv::Mat red = (channels[2] > 200) & (channels[1] < 80) & (channels[0] < 80);
  std::vector<cv::Point> points;
  cv::findNonZero(red, points);
  const cv::Rect box = cv::boundingRect(points);
  EXPECT_NEAR(box.width, box.height, 2);
  EXPECT_GT(box.height, 200);
}

TEST(Figure, RasterAndBandsAreDrawnBeneathLines) {
  Figure figure(500, 400);
  Axes& ax = figure.At(0);
  cv::Mat cells(4, 4, CV_8UC3, cv::Scalar(0, 0, 255));  // red in BGR
  ax.Raster(cells, 0, 1, 0, 1, 1.0);
  ax.HorizontalBand(0.9, std::numeric_limits<double>::infinity(), {0, 0, 255}, 0.3, "limit");
  ax.SetXLimits(0, 1);
  ax.SetYLimits(0, 1);
  const cv::Mat image = figure.Render();
  // The middle of the panel is red.
  const cv::Vec3b centre = image.at<cv::Vec3b>(200, 280);
  EXPECT_GT(centre[2], 200);
  EXPECT_LT(centre[0], 60);
}

TEST(Figure, DashedLinesLeaveGaps) {
  Figure solid(400, 300), dashed(400, 300);
  solid.At(0).Plot({0, 1}, {0.5, 0.5}, LineStyle(kBlack, 2));
  dashed.At(0).Plot({0, 1}, {0.5, 0.5}, LineStyle(kBlack, 2, Dash::kDashed));
  for (Figure* f : {&solid, &dashed}) {
    f->At(0).SetYLimits(0, 1);
    f->At(0).SetGrid(false);
  }
  const cv::Rect inside(120, 100, 200, 80);
  const int a = DarkPixels(solid.Render(), inside);
  const int b = DarkPixels(dashed.Render(), inside);
  EXPECT_GT(a, 0);
  EXPECT_LT(b, a * 0.8);
  EXPECT_GT(b, a * 0.3);
}

TEST(Figure, SharedLegendFitsBelowThePanels) {
  Figure figure(800, 300, 1, 3);
  for (int c = 0; c < 3; ++c) figure.At(0, c).Plot({0, 1}, {0, 1}, LineStyle(Palette(c)));
  for (int i = 0; i < 12; ++i) {
    figure.AddSharedLegendEntry({"session " + std::to_string(i), LineStyle(Palette(i), 2)});
  }
  const cv::Mat image = figure.Render();
  EXPECT_GT(DarkPixels(image, cv::Rect(0, 250, 800, 50)), 100);
  const auto png = EncodePng(image);
  std::ofstream(OutputPath("plot_shared_legend.png"), std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
}

}  // namespace
}  // namespace demoplan::plot
