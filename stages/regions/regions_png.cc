#include "stages/regions/regions_png.h"

#include <cmath>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace demoplan {

namespace {

// Well-separated hues by the golden angle, BGR.
cv::Vec3b RegionColour(int region) {
  const double hue = std::fmod(region * 137.50776, 360.0);
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(hue / 2.0, 150 + 60 * (region % 2), 230 - 40 * (region % 3)));
  cv::Mat bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  return bgr.at<cv::Vec3b>(0, 0);
}

}  // namespace

void WriteRegionsPng(const Regions& regions, const std::string& path, int scale,
                     const std::vector<std::vector<Eigen::Vector2d>>& paths) {
  const PlanningGrid& grid = regions.grid;
  cv::Mat image(grid.ny * scale, grid.nx * scale, CV_8UC3, cv::Scalar(255, 255, 255));
  std::vector<std::uint8_t> exit(grid.cells(), 0);
  for (auto c : regions.exit_cells) exit[c] = 1;
  for (int c = 0; c < grid.cells(); ++c) {
    const int label = regions.labels[c];
    cv::Vec3b colour(255, 255, 255);
    if (label == 0) {
      colour = cv::Vec3b(40, 40, 220);
    } else if (label > 0) {
      colour = RegionColour(label);
    } else if (label == Regions::kUnreachable) {
      colour = cv::Vec3b(160, 160, 160);
    }
    if (exit[c] && label >= 0) colour = colour * 0.6;
    const int x = grid.Column(c) * scale;
    const int y = (grid.ny - 1 - grid.Row(c)) * scale;
    image(cv::Rect(x, y, scale, scale)).setTo(cv::Scalar(colour[0], colour[1], colour[2]));
  }
  const auto pixel = [&](const Eigen::Vector2d& p) {
    const Eigen::Vector2d g = (p - grid.origin) / grid.cell * scale;
    return cv::Point(static_cast<int>(std::lround(g.x())),
                     static_cast<int>(std::lround(grid.ny * scale - g.y())));
  };
  for (const auto& polyline : paths) {
    for (std::size_t i = 1; i < polyline.size(); ++i) {
      cv::line(image, pixel(polyline[i - 1]), pixel(polyline[i]), cv::Scalar(30, 30, 30), 1,
               cv::LINE_AA);
    }
  }
  for (Eigen::Index s = 0; s < regions.goal_points.rows(); ++s) {
    cv::circle(image, pixel(regions.goal_points.row(s).transpose()), std::max(2, scale),
               cv::Scalar(0, 0, 0), cv::FILLED);
  }
  if (!cv::imwrite(path, image)) throw std::runtime_error("could not write " + path);
}

}  // namespace demoplan
