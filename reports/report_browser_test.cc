// The report as a reader sees it: index.html opened in headless Chromium
// (Debian's `chromium`, listed in scripts/packages.txt), a screenshot that
// is not blank, every image loaded and nothing on the console.

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "reports/report.h"
#include "testing/synthetic_world.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A page beside index.html that, once everything has loaded, writes into
// <body> how many images there are and which did not load.
constexpr const char* kImageCheck = R"(<script>
window.addEventListener("load", () => {
  const images = Array.from(document.images);
  const broken = images.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.getAttribute("src"));
  document.body.setAttribute("data-images", String(images.length));
  document.body.setAttribute("data-broken", broken.join(" "));
});
</script>
)";

struct BrowserResult {
  int exit_code = -1;
  std::string dom;      // --dump-dom
  std::string console;  // the page's console lines from Chromium's log
};

// Runs headless Chromium on `page` with a profile of its own; `mode` is
// "--dump-dom" or "--screenshot=FILE".
BrowserResult Chromium(const fs::path& page, const std::string& mode, const fs::path& work) {
  const fs::path out = work / "stdout.txt", err = work / "stderr.txt";
  const std::string command =
      "chromium --headless --no-sandbox --disable-gpu --hide-scrollbars --run-all-compositor-stages-before-draw --user-data-dir='" +
      (work / "profile").string() +
      "' --enable-logging=stderr --log-level=0 --virtual-time-budget=10000 --window-size=1400,2400 " + mode +
      " 'file://" + fs::absolute(page).string() + "' > '" + out.string() + "' 2> '" + err.string() + "'";
  BrowserResult r;
  r.exit_code = std::system(command.c_str());
  r.dom = Slurp(out);
  std::istringstream lines(Slurp(err));
  for (std::string line; std::getline(lines, line);) {
    if (line.find(":CONSOLE") != std::string::npos) r.console += line + "\n";
  }
  return r;
}

std::string Attribute(const std::string& dom, const std::string& name) {
  std::smatch m;
  return std::regex_search(dom, m, std::regex("<body[^>]*\\s" + name + "=\"([^\"]*)\"")) ? m[1].str() : "<missing>";
}

fs::path WriteReport(const fs::path& dir) {
  const SyntheticWorld world = MakeSyntheticWorld(6, 7);
  const Report report = RunReport(ReportInputsOf(world), ReportOptions{}, SilentReporter());
  fs::create_directories(dir);
  for (const auto& [file, bytes] : report.files) {
    std::ofstream(dir / file, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }
  std::ofstream(dir / "summary.json") << report.summary_json.dump(2) << "\n";
  return dir / "index.html";
}

// The page with the image check added before </body>.
fs::path WithImageCheck(const fs::path& page) {
  std::string html = Slurp(page);
  html.insert(html.rfind("</body>"), kImageCheck);
  const fs::path checked = page.parent_path() / "image_check.html";
  std::ofstream(checked) << html;
  return checked;
}

class ReportInChromium : public testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(std::system("command -v chromium > /dev/null"), 0)
        << "headless Chromium is needed: apt-get install chromium (scripts/packages.txt)";
    work_ = fs::path(testing::TempDir()) / ("report_browser_" + std::to_string(::getpid()));
    fs::remove_all(work_);
    fs::create_directories(work_);
  }
  void TearDown() override { fs::remove_all(work_); }
  fs::path work_;
};

TEST_F(ReportInChromium, EveryImageLoadsAndTheConsoleStaysQuiet) {
  const fs::path page = WriteReport(work_ / "report");
  const BrowserResult r = Chromium(WithImageCheck(page), "--dump-dom", work_);
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_EQ(Attribute(r.dom, "data-images"), "9");
  EXPECT_EQ(Attribute(r.dom, "data-broken"), "");
  EXPECT_EQ(r.console, "");
}

TEST_F(ReportInChromium, TheScreenshotIsNotBlank) {
  const fs::path page = WriteReport(work_ / "report");
  const fs::path shot = work_ / "screenshot.png";
  const BrowserResult r = Chromium(page, "--screenshot='" + shot.string() + "'", work_);
  ASSERT_EQ(r.exit_code, 0);
  const cv::Mat image = cv::imread(shot.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty()) << "no screenshot at " << shot;
  EXPECT_EQ(image.cols, 1400);
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  // Ink (text, tables, figures) over a good part of the page, and colour:
  // the figures drew, not only the text.
  EXPECT_GT(cv::countNonZero(grey < 200), image.total() / 50);
  cv::Mat hsv;
  cv::cvtColor(image, hsv, cv::COLOR_BGR2HSV);
  std::vector<cv::Mat> channels;
  cv::split(hsv, channels);
  EXPECT_GT(cv::countNonZero(channels[1] > 80), image.total() / 100);
  if (const char* dir = std::getenv("DEMOPLAN_FIGURE_DIR")) fs::copy_file(shot, fs::path(dir) / "report_screenshot.png", fs::copy_options::overwrite_existing);
}

// The checks can fail: a missing image and a console message are seen.
TEST_F(ReportInChromium, ABrokenImageAndAConsoleErrorAreCaught) {
  const fs::path page = work_ / "broken.html";
  std::ofstream(page) << "<!DOCTYPE html><html><body><img src=\"missing.png\"><img src=\"also-missing.svg\">"
                         "<script>console.error(\"boom\");</script></body></html>";
  const BrowserResult r = Chromium(WithImageCheck(page), "--dump-dom", work_);
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_EQ(Attribute(r.dom, "data-images"), "2");
  EXPECT_EQ(Attribute(r.dom, "data-broken"), "missing.png also-missing.svg");
  EXPECT_NE(r.console.find("boom"), std::string::npos);
}

}  // namespace
}  // namespace demoplan
