#include "reports/report.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "schemas/schema.h"
#include "testing/synthetic_world.h"

namespace demoplan {
namespace {

ReportInputs InputsOf(const SyntheticWorld& w) {
  ReportInputs in = ReportInputsOf(w);
  InputProvenance p;
  p.stage = "neighbours";
  p.type = "graph";
  p.schema_version = 1;
  p.key = "0123456789abcdef";
  p.header.content_hash = "feedfacefeedfacefeedface";
  p.header.stage_version = 1;
  p.header.demoplan_version = "0.1.0";
  p.header.params = {{"neighbours.k", 8}, {"neighbours.connect", "connect"}};
  p.summary = "two graphs";
  in.provenance.push_back(p);
  return in;
}

// The files index.html names as images.
std::vector<std::string> ImagesOf(const std::string& html) {
  std::vector<std::string> files;
  const std::regex src(R"(<img src="([^"]+)\")");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), src); it != std::sregex_iterator(); ++it) {
    files.push_back((*it)[1]);
  }
  return files;
}

void WriteOut(const Report& report, const std::string& dir) {
  std::filesystem::create_directories(dir);
  for (const auto& [path, bytes] : report.files) {
    std::ofstream(dir + "/" + path, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }
  std::ofstream(dir + "/summary.json") << report.summary_json.dump(2) << "\n";
}

TEST(Report, EveryFigureThePageNamesIsAValidPngOfSensibleSize) {
  const SyntheticWorld world = MakeSyntheticWorld(6, 7);
  const Report report = RunReport(InputsOf(world), ReportOptions{}, SilentReporter());
  ASSERT_TRUE(report.files.count("index.html"));
  const auto& bytes = report.files.at("index.html");
  const std::string html(bytes.begin(), bytes.end());
  const auto images = ImagesOf(html);
  // The paper's figures in its order (3 to 8), then the report's own.
  const std::vector<std::string> expected = {"fig3_regions.png",       "fig4_projection.png",
                                             "fig5_embeddings.png",    "fig6_triangulation.png",
                                             "fig7_regions_plans.png", "fig8_residual_variance.png",
                                             "lifted_plan.png",        "assessment_features.png",
                                             "assessment.png"};
  EXPECT_EQ(images, expected);
  for (const auto& file : images) {
    ASSERT_TRUE(report.files.count(file)) << file;
    const auto& png = report.files.at(file);
    ASSERT_GT(png.size(), 8u);
    EXPECT_EQ(std::string(png.begin() + 1, png.begin() + 4), "PNG") << file;
    const cv::Mat image = cv::imdecode(png, cv::IMREAD_COLOR);
    ASSERT_FALSE(image.empty()) << file;
    EXPECT_GE(image.cols, 600) << file;
    EXPECT_GE(image.rows, 380) << file;
    EXPECT_LE(image.cols, 2400) << file;
    EXPECT_LE(image.rows, 2000) << file;
    // Its SVG beside it, linked from the caption, of the same size.
    const std::string svg_file = file.substr(0, file.size() - 4) + ".svg";
    ASSERT_TRUE(report.files.count(svg_file)) << svg_file;
    const std::string svg(report.files.at(svg_file).begin(), report.files.at(svg_file).end());
    EXPECT_NE(svg.find("viewBox=\"0 0 " + std::to_string(image.cols) + " " + std::to_string(image.rows) + "\""),
              std::string::npos)
        << svg_file;
    EXPECT_NE(html.find("<a href=\"" + svg_file + "\">SVG</a>"), std::string::npos) << svg_file;
    // The page shows it at its own size.
    EXPECT_NE(html.find("src=\"" + file + "\" width=\"" + std::to_string(image.cols) + "\" height=\"" +
                        std::to_string(image.rows) + "\""),
              std::string::npos)
        << file;
  }
  EXPECT_NE(html.find("neighbours.k"), std::string::npos);
  EXPECT_NE(html.find("feedfacefeed"), std::string::npos);
  EXPECT_NE(html.find("0123456789abcdef"), std::string::npos);
  const char* dir = std::getenv("DEMOPLAN_FIGURE_DIR");
  WriteOut(report, std::string(dir != nullptr ? dir : testing::TempDir().c_str()) + "/report");
}

TEST(Report, SummaryJsonHoldsTheContractKeys) {
  const SyntheticWorld world = MakeSyntheticWorld(6, 7);
  const nlohmann::json j = SummaryJson(InputsOf(world));
  ASSERT_TRUE(j["residual_variance"].contains("stisomap"));
  EXPECT_EQ(j["residual_variance"]["stisomap"].size(), 8u);
  EXPECT_EQ(j["residual_variance_by_group"]["inexperienced"]["svd"].size(), 8u);
  EXPECT_EQ(j["elbow"]["isomap"], 2);
  EXPECT_EQ(j["regions"]["count"], world.regions.count());
  EXPECT_EQ(j["regions"]["coverage"], 1.0);
  EXPECT_EQ(j["regions"]["invariant_violations"], 0);
  EXPECT_EQ(j["plans"]["attempted"], 2);
  EXPECT_EQ(j["plans"]["succeeded"], 1);
  EXPECT_EQ(j["plans"]["margins"]["plans"].size(), 1u);
  EXPECT_EQ(j["plans"]["lengths"]["plans"].size(), 1u);
  // The baselines beside the combined score.
  ASSERT_TRUE(j["assessment_metrics"]["features"].is_array());
  EXPECT_EQ(j["assessment_metrics"]["features"].size(), world.assessment.agreement.size());
  EXPECT_TRUE(j["assessment_metrics"]["features"][0].contains("auc"));
  EXPECT_FALSE(j["assessment_metrics"]["verdict"].get<std::string>().empty());
  ASSERT_EQ(j["assessment"].size(), world.assessment.demonstrators.size());
  for (const auto& row : j["assessment"]) {
    for (const char* key : {"demonstrator", "sessions", "label", "score", "level"}) {
      EXPECT_TRUE(row.contains(key)) << key;
    }
  }
}

TEST(Report, SummaryJsonReportsDemonstrationStartsApartAndSaysWhenThereAreNoJointLimits) {
  SyntheticWorld world = MakeSyntheticWorld(6, 7);
  {
    const nlohmann::json j = SummaryJson(InputsOf(world));
    EXPECT_EQ(j["plans"]["demonstration_starts"], (nlohmann::json{{"attempted", 1}, {"succeeded", 1}}));
    EXPECT_EQ(j["plans"]["random_starts"], (nlohmann::json{{"attempted", 0}, {"succeeded", 0}}));
    EXPECT_EQ(j["plans"]["length_ratio_to_own_demonstration"], (nlohmann::json{{"median", 0.91}, {"max", 0.91}}));
    EXPECT_EQ(j["plans"]["max_joint_step"]["plans"], 0.05);
    EXPECT_EQ(j["plans"]["max_joint_step"]["demonstrations"], 0.06);
    EXPECT_EQ(j["plans"]["joint_limits"], "from the robot model");
    EXPECT_TRUE(j["plans"]["margins"].is_object());
  }
  // No robot model: the margins are not numbers, and neither the summary
  // nor the page prints them as such.
  world.plans.metrics["joint_limits"] = "no joint limits";
  world.plans.metrics["margin"] = {{"plans_mean", nullptr}, {"plans_min", nullptr},
                                   {"demonstrations_mean", nullptr}, {"demonstrations_min", nullptr}};
  for (Plan& p : world.plans.plans) p.margin = p.margin_fraction = std::nan("");
  const Report report = RunReport(InputsOf(world), ReportOptions{}, SilentReporter());
  const nlohmann::json& j = report.summary_json;
  EXPECT_EQ(j["plans"]["joint_limits"], "no joint limits");
  EXPECT_EQ(j["plans"]["margins"], "no joint limits");
  EXPECT_EQ(j["plans"]["margin_fractions"], "no joint limits");
  const std::regex nan_word("\\bnan\\b", std::regex::icase);
  EXPECT_FALSE(std::regex_search(j.dump(), nan_word));
  const auto& bytes = report.files.at("index.html");
  const std::string html(bytes.begin(), bytes.end());
  EXPECT_FALSE(std::regex_search(html, nan_word));
  EXPECT_NE(html.find("no joint limits"), std::string::npos);
  EXPECT_NE(html.find("demonstration starts planned"), std::string::npos);
}

TEST(Report, ArtifactRoundTripsAndValidates) {
  const SyntheticWorld world = MakeSyntheticWorld(4, 7);
  const Report report = RunReport(InputsOf(world), ReportOptions{}, SilentReporter());
  const Artifact a = report.ToArtifact();
  ValidateArtifact(a, "report");
  const Report back = Report::FromArtifact(a);
  EXPECT_EQ(back.files, report.files);
  EXPECT_EQ(back.summary_json, report.summary_json);
}

TEST(Report, SameInputsGiveTheSameBytes) {
  const SyntheticWorld world = MakeSyntheticWorld(4, 7);
  const Report a = RunReport(InputsOf(world), ReportOptions{}, SilentReporter());
  const Report b = RunReport(InputsOf(world), ReportOptions{}, SilentReporter());
  EXPECT_EQ(a.ToArtifact().ComputeContentHash(), b.ToArtifact().ComputeContentHash());
}

TEST(Report, MissingInputsLeaveTheirPartsOutAndSaySo) {
  const SyntheticWorld world = MakeSyntheticWorld(4, 7);
  ReportInputs in;
  in.trajectories = &world.trajectories;
  in.residuals = &world.residuals;
  const Report report = RunReport(in, ReportOptions{}, SilentReporter());
  const auto& bytes = report.files.at("index.html");
  const std::string html(bytes.begin(), bytes.end());
  EXPECT_EQ(ImagesOf(html), std::vector<std::string>{"fig8_residual_variance.png"});
  EXPECT_TRUE(report.files.count("fig8_residual_variance.svg"));
  EXPECT_NE(html.find("Not shown"), std::string::npos);
  EXPECT_EQ(report.summary_json["plans"]["attempted"], 0);
  EXPECT_TRUE(report.summary_json["assessment"].is_array());
}

// Each caption says what to look at, with numbers formatted for people.
TEST(Report, CaptionsSayWhatToLookAt) {
  const SyntheticWorld world = MakeSyntheticWorld(6, 7);
  const Report report = RunReport(InputsOf(world), ReportOptions{}, SilentReporter());
  const std::string html(report.files.at("index.html").begin(), report.files.at("index.html").end());
  const std::regex caption("<figcaption>([^<]*)");
  int captions = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), caption); it != std::sregex_iterator(); ++it) {
    ++captions;
    EXPECT_NE((*it)[1].str().find("Look"), std::string::npos) << (*it)[1];
  }
  EXPECT_EQ(captions, 9);
  // The waypoint rule actually used, named in figure 7's caption.
  EXPECT_NE(html.find("waypoint rule \u201c" + world.regions.waypoint_policy), std::string::npos);
  EXPECT_EQ(html.find("e+0"), std::string::npos);  // no exponent notation for people
}

// Figure 4 draws at most report.links_shown correspondences, and says how
// many of how many.
TEST(Report, FewerCorrespondenceLinksAndTheCaptionCountsThem) {
  const SyntheticWorld world = MakeSyntheticWorld(6, 7);
  const std::size_t total = world.graphs.methods.at("stisomap").correspondences.size();
  ASSERT_GT(total, 20u);
  ReportOptions options;
  options.links_shown = 10;
  const Report report = RunReport(InputsOf(world), options, SilentReporter());
  const std::string html(report.files.at("index.html").begin(), report.files.at("index.html").end());
  EXPECT_NE(html.find("10 of " + std::to_string(total) + " correspondences are drawn"), std::string::npos);
  EXPECT_LE(ReportOptions{}.links_shown, 1000);
}

// Parameters that differ from the defaults are marked; each origin cell
// names its parameter for the export's --set marks.
TEST(Report, ParameterTableMarksWhatDiffersFromTheDefault) {
  const SyntheticWorld world = MakeSyntheticWorld(4, 7);
  ReportInputs in = InputsOf(world);
  in.param_defaults = {{"neighbours.k", 8}, {"neighbours.connect", "largest"}};
  const Report report = RunReport(in, ReportOptions{}, SilentReporter());
  const std::string html(report.files.at("index.html").begin(), report.files.at("index.html").end());
  EXPECT_NE(html.find("<tr><td>neighbours.k</td><td>8</td><td>neighbours</td><td>8</td>"
                      "<td data-param=\"neighbours.k\">default</td></tr>"),
            std::string::npos);
  EXPECT_NE(html.find("<tr class=\"changed\"><td>neighbours.connect</td><td>connect</td><td>neighbours</td>"
                      "<td>largest</td><td data-param=\"neighbours.connect\"><strong>changed</strong></td></tr>"),
            std::string::npos);
  EXPECT_NE(html.find("1 parameter differs from the default"), std::string::npos);
}

TEST(Report, RendersEveryFileOfALargerWorld) {
  const SyntheticWorld world = MakeSyntheticWorld(12, 7);
  const Report report = RunReport(InputsOf(world), ReportOptions{}, SilentReporter());
  ASSERT_FALSE(report.files.empty());
  for (const auto& file : report.files) EXPECT_FALSE(file.second.empty()) << file.first;
}

}  // namespace
}  // namespace demoplan
