#ifndef DEMOPLAN_TESTING_FIGURE_TESTING_H_
#define DEMOPLAN_TESTING_FIGURE_TESTING_H_

// What the report's tests check in a rendered figure: its PNG decoded for
// pixel counts, its SVG's structure, and files left for a person to see.

#include <cstdlib>
#include <fstream>
#include <regex>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "reports/plot.h"

namespace demoplan::testing_figures {

// The PNG as 8-bit BGR (OpenCV decodes; it does not draw).
inline cv::Mat Decode(const plot::Rendered& figure) {
  return cv::imdecode(figure.png, cv::IMREAD_COLOR);
}

// Where a test may leave its figure (PNG and SVG) for a person to look at.
inline void Save(const std::string& stem, const plot::Rendered& figure) {
  const char* dir = std::getenv("DEMOPLAN_FIGURE_DIR");
  const std::string base = std::string(dir != nullptr ? dir : testing::TempDir().c_str()) + "/" + stem;
  std::ofstream(base + ".png", std::ios::binary)
      .write(reinterpret_cast<const char*>(figure.png.data()), static_cast<std::streamsize>(figure.png.size()));
  std::ofstream(base + ".svg", std::ios::binary) << figure.svg;
}

inline int Occurrences(const std::string& text, const std::string& pattern) {
  const std::regex re(pattern);
  return static_cast<int>(std::distance(std::sregex_iterator(text.begin(), text.end(), re), std::sregex_iterator()));
}

// Glyphs placed in the SVG: cairo writes each character of text as a use of
// a glyph outline.
inline int GlyphUses(const std::string& svg) { return Occurrences(svg, "<use xlink:href=\"#glyph"); }

// An SVG document of the figure's size: the XML prolog, one <svg> element
// with its width, height and viewBox, closed at the end, and drawing in it.
inline void ExpectSvgOfSize(const plot::Rendered& figure) {
  const std::string& svg = figure.svg;
  ASSERT_FALSE(svg.empty());
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  const std::string size = "width=\"" + std::to_string(figure.width) + "pt\" height=\"" +
                           std::to_string(figure.height) + "pt\" viewBox=\"0 0 " +
                           std::to_string(figure.width) + " " + std::to_string(figure.height) + "\"";
  EXPECT_NE(svg.find(size), std::string::npos) << svg.substr(0, 300);
  EXPECT_EQ(Occurrences(svg, "<svg "), 1);
  EXPECT_NE(svg.find("</svg>", svg.size() > 16 ? svg.size() - 16 : 0), std::string::npos);
  EXPECT_GT(Occurrences(svg, "<path "), 20);
}

}  // namespace demoplan::testing_figures

#endif  // DEMOPLAN_TESTING_FIGURE_TESTING_H_
