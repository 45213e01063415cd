#include "reports/plot.h"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "testing/figure_testing.h"

namespace demoplan::plot {
namespace {

using testing_figures::Decode;
using testing_figures::GlyphUses;
using testing_figures::Save;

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

// A range that hugs its data (a panel of one joint, one skill feature)
// still gets a scale. Labels may come as close as half the spacing, and
// some step of 1, 2 or 5 lies between that and 2.5 times it, so an axis of
// 140 px at 55 px spacing has two labels at least and one of 210 px three.
TEST(LabelledTicks, TightRangesGetAScale) {
  std::mt19937 random(6);
  std::uniform_real_distribution<double> centre(-5, 5), log_width(-3, 3), pixels(140, 600);
  for (int i = 0; i < 3000; ++i) {
    const double width = std::pow(10.0, log_width(random));
    const double lo = centre(random) * width, hi = lo + width, px = pixels(random);
    const auto ticks = LabelledTicks(lo, hi, px, 55);
    ASSERT_GE(ticks.size(), 2u) << lo << " .. " << hi << " over " << px << " px";
    if (px >= 210) {
      EXPECT_GE(ticks.size(), 3u) << lo << " .. " << hi << " over " << px << " px";
    }
    for (double t : ticks) EXPECT_TRUE(t >= lo - 1e-9 * width && t <= hi + 1e-9 * width);
    EXPECT_GE((ticks[1] - ticks[0]) / width * px, 55 / 2.0 - 1e-6);
  }
  // 0.68 .. 0.99 over 180 px: NiceTicks alone labels only 0.8.
  ASSERT_EQ(NiceTicks(0.68, 0.99, 180 / 95).size(), 1u);
  EXPECT_GE(LabelledTicks(0.68, 0.99, 180, 95).size(), 2u);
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
  const Rendered rendered = figure.Render();
  Save("plot_two_panels", rendered);
  const cv::Mat image = Decode(rendered);
  ASSERT_EQ(image.cols, 900);
  ASSERT_EQ(image.rows, 420);
  EXPECT_GT(DarkPixels(image, cv::Rect(0, 0, 450, 420)), 500);
  EXPECT_GT(DarkPixels(image, cv::Rect(450, 0, 450, 420)), 500);
  testing_figures::ExpectSvgOfSize(rendered);
}

TEST(Figure, RenderingTwiceGivesTheSameBytes) {
  auto draw = [] {
    Figure figure(500, 360);
    figure.At(0).Cells({0, 1, -1, 0}, 2, 2, {{200, 0, 0}, {0, 200, 0}}, 0, 1, 0, 1, 1.0);
    figure.At(0).Plot({0, 1}, {0, 1}, LineStyle(kBlack, 2), "diagonal");
    figure.SetTitle("reproducible");
    return figure.Render();
  };
  const Rendered a = draw(), b = draw();
  EXPECT_EQ(a.png, b.png);
  EXPECT_EQ(a.svg, b.svg);
  // Nothing that changes from run to run: no dates, no process-wide ids.
  EXPECT_EQ(a.svg.find("date"), std::string::npos);
  EXPECT_EQ(a.svg.find("surface2\""), std::string::npos);
}

TEST(CompactSvg, JoinsConsecutiveOpaquePathsOfOneStyleAndRoundsToHundredths) {
  const std::string a = "<path style=\"stroke:rgb(0%,0%,0%);stroke-opacity:1;\" d=\"M 1.123456 2 L 3.999999 -0.001 \" transform=\"matrix(1,0,0,-1,0,9)\"/>";
  const std::string b = "<path style=\"stroke:rgb(0%,0%,0%);stroke-opacity:1;\" d=\"M 5 6 L 7.5 8 \" transform=\"matrix(1,0,0,-1,0,9)\"/>";
  const std::string faint = "<path style=\"stroke:rgb(0%,0%,0%);stroke-opacity:0.3;\" d=\"M 1 1 L 2 2 \"/>";
  EXPECT_EQ(CompactSvg("<svg>\n" + a + "\n" + b + "\n</svg>"),
            "<svg>\n<path style=\"stroke:rgb(0%,0%,0%);stroke-opacity:1;\" d=\"M 1.12 2 L 4 0  M 5 6 L 7.5 8 \" transform=\"matrix(1,0,0,-1,0,9)\"/>\n</svg>");
  // Translucent paths stay apart (their overlaps would lose a layer), and
  // so do paths with something between them.
  EXPECT_EQ(CompactSvg(faint + "\n" + faint), "<path style=\"stroke:rgb(0%,0%,0%);stroke-opacity:0.3;\" d=\"M 1 1 L 2 2 \"/>\n<path style=\"stroke:rgb(0%,0%,0%);stroke-opacity:0.3;\" d=\"M 1 1 L 2 2 \"/>");
  EXPECT_EQ(CompactSvg(b + "<g/>" + b), b + "<g/>" + b);
  // Anything else passes through unchanged.
  EXPECT_EQ(CompactSvg("<svg><path d=\"M 1.23456 0\"/></svg>"), "<svg><path d=\"M 1.23456 0\"/></svg>");
}

TEST(NormaliseSvgIds, RenumbersSurfacesInOrderOfAppearance) {
  EXPECT_EQ(NormaliseSvgIds("<g id=\"surface17\"><use xlink:href=\"#surface9\"/></g><x href=\"#surface17\"/>"),
            "<g id=\"surface1\"><use xlink:href=\"#surface2\"/></g><x href=\"#surface1\"/>");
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
  const cv::Mat image = Decode(figure.Render());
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

TEST(Figure, CellsAndBandsAreDrawnWhereTheirDataIs) {
  Figure figure(500, 400);
  Axes& ax = figure.At(0);
  // Left half red, right half empty.
  std::vector<int> index(16, -1);
  for (int iy = 0; iy < 4; ++iy) index[iy * 4] = index[iy * 4 + 1] = 0;
  ax.Cells(index, 4, 4, {{255, 0, 0}}, 0, 1, 0, 1, 1.0);
  ax.HorizontalBand(0.9, std::numeric_limits<double>::infinity(), {0, 0, 255}, 0.3, "limit");
  ax.SetXLimits(0, 1);
  ax.SetYLimits(0, 1);
  ax.SetGrid(false);
  ax.HideLegend();
  const Rendered rendered = figure.Render();
  const cv::Mat image = Decode(rendered);
  // The plot area spans x 72..484, y 30..352 (plot::Figure's margins).
  const cv::Vec3b left = image.at<cv::Vec3b>(200, 150), right = image.at<cv::Vec3b>(200, 400);
  EXPECT_GT(left[2], 200);
  EXPECT_LT(left[0], 60);
  EXPECT_GT(right[0], 240);  // white
  EXPECT_GT(right[2], 240);
  // The band tints the top of the right half blue.
  const cv::Vec3b band = image.at<cv::Vec3b>(40, 400);
  EXPECT_GT(band[0], band[2] + 40);
  // One rectangle per row's run of cells, at least.
  EXPECT_GE(testing_figures::Occurrences(rendered.svg, "<path "), 4);
}

TEST(Cells, RefusesAnIndexOfTheWrongSize) {
  Axes ax;
  EXPECT_THROW(ax.Cells({0, 1, 2}, 2, 2, {{0, 0, 0}}, 0, 1, 0, 1, 1.0), std::invalid_argument);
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
  const int a = DarkPixels(Decode(solid.Render()), inside);
  const int b = DarkPixels(Decode(dashed.Render()), inside);
  EXPECT_GT(a, 0);
  EXPECT_LT(b, a * 0.8);
  EXPECT_GT(b, a * 0.3);
}

TEST(Figure, SharedLegendFitsBelowThePanelsAndWritesEveryLetter) {
  auto draw = [](int entries) {
    Figure figure(800, 300, 1, 3);
    for (int c = 0; c < 3; ++c) figure.At(0, c).Plot({0, 1}, {0, 1}, LineStyle(Palette(c)));
    for (int i = 0; i < entries; ++i) {
      figure.AddSharedLegendEntry({"session" + std::to_string(i % 10), LineStyle(Palette(i), 2)});
    }
    return figure.Render();
  };
  const Rendered rendered = draw(12);
  Save("plot_shared_legend", rendered);
  EXPECT_GT(DarkPixels(Decode(rendered), cv::Rect(0, 250, 800, 50)), 100);
  // One more entry of 8 characters places 8 more glyphs in the SVG.
  EXPECT_EQ(GlyphUses(draw(13).svg) - GlyphUses(rendered.svg), 8);
}

}  // namespace
}  // namespace demoplan::plot
