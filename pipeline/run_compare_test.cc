// Comparing runs on hand-written records and summaries.
#include "pipeline/run_compare.h"

#include <gtest/gtest.h>

namespace demoplan {
namespace {

using nlohmann::json;

TEST(DiffParams, ListsChangedAddedAndRemovedParametersByName) {
  const json before = {{"neighbours.k", 8}, {"denoise.smoother", "whittaker"}, {"old", true}};
  const json after = {{"neighbours.k", 10}, {"denoise.smoother", "whittaker"}, {"new", 0.5}};
  const auto changes = DiffParams(before, after);
  ASSERT_EQ(changes.size(), 3u);
  EXPECT_EQ(changes[0].name, "neighbours.k");
  EXPECT_EQ(changes[0].before, 8);
  EXPECT_EQ(changes[0].after, 10);
  EXPECT_EQ(changes[1].name, "new");
  EXPECT_TRUE(changes[1].before.is_null());
  EXPECT_EQ(changes[2].name, "old");
  EXPECT_TRUE(changes[2].after.is_null());
  EXPECT_TRUE(DiffParams(before, before).empty());
}

json Summary(double isomap_r2, int isomap_elbow) {
  return {{"dataset", "planar-slot"},
          {"residual_variance", {{"isomap", {0.43, isomap_r2, 0.15}}, {"svd", {0.47, 0.11, 0.03}}}},
          {"residual_variance_stderr", {{"isomap", {0.0, 0.01, 0.0}}}},
          {"elbow", {{"isomap", isomap_elbow}, {"svd", 3}}},
          {"regions", {{"count", 20}, {"coverage", 1.0}}},
          {"plans", {{"succeeded", 32}, {"lengths", {{"plans", {0.8, 6.8}}, {"plans_mean", 3.66}}}}},
          {"assessment",
           {{{"demonstrator", "expert1"}, {"rank", 1}, {"score", 0.3}, {"spread", 0.2}},
            {{"demonstrator", "novice1"}, {"rank", 2}, {"score", -0.5}}}},
          {"assessment_metrics",
           {{"auc", 1.0}, {"score_rule", std::string(200, 'x')}, {"positive_label", "experienced"}}},
          {"stages", {{"embed", {{"seconds", 0.9}}}}}};
}

TEST(HeadlineMetrics, NamesEveryResidualVarianceDimensionAndLeavesOutListsTimingsAndProse) {
  const auto metrics = HeadlineMetrics(Summary(0.1986, 2));
  std::map<std::string, json> by_name(metrics.begin(), metrics.end());
  EXPECT_EQ(by_name.size(), metrics.size()) << "a name twice";
  EXPECT_EQ(by_name.at("residual_variance.isomap.R(2)"), 0.1986);
  EXPECT_EQ(by_name.at("residual_variance.svd.R(3)"), 0.03);
  EXPECT_EQ(by_name.at("elbow.isomap"), 2);
  EXPECT_EQ(by_name.at("regions.coverage"), 1.0);
  EXPECT_EQ(by_name.at("plans.succeeded"), 32);
  EXPECT_EQ(by_name.at("plans.lengths.plans_mean"), 3.66);
  EXPECT_EQ(by_name.at("assessment.expert1.rank"), 1);
  EXPECT_EQ(by_name.at("assessment.novice1.score"), -0.5);
  EXPECT_EQ(by_name.at("assessment_metrics.positive_label"), "experienced");
  EXPECT_EQ(by_name.at("dataset"), "planar-slot");
  for (const auto& [name, value] : metrics) {
    EXPECT_NE(name.rfind("stages", 0), 0u) << name;
    EXPECT_NE(name.rfind("residual_variance_stderr", 0), 0u) << name;
    EXPECT_NE(name, "assessment_metrics.score_rule");
    EXPECT_EQ(name.find("lengths.plans."), std::string::npos) << name;
  }
  EXPECT_EQ(by_name.count("assessment.expert1.spread"), 0u);
}

TEST(DiffMetrics, KeepsOnlyWhatMovedUnlessAllAreAskedFor) {
  const json a = Summary(0.1986, 2);
  json b = Summary(0.215, 3);
  b["regions"]["unreachable_cells"] = 4;  // reported only by the newer run
  const auto moved = DiffMetrics(a, b, false);
  std::map<std::string, ValueChange> by_name;
  for (const auto& c : moved) by_name.emplace(c.name, c);
  ASSERT_EQ(by_name.size(), 3u);
  EXPECT_EQ(by_name.at("residual_variance.isomap.R(2)").before, 0.1986);
  EXPECT_EQ(by_name.at("residual_variance.isomap.R(2)").after, 0.215);
  EXPECT_EQ(by_name.at("elbow.isomap").after, 3);
  EXPECT_TRUE(by_name.at("regions.unreachable_cells").before.is_null());
  EXPECT_EQ(DiffMetrics(a, b, true).size(), HeadlineMetrics(b).size());
  EXPECT_TRUE(DiffMetrics(a, a, false).empty());
}

TEST(FormatMetric, FourSignificantDigitsIntegersInThousandsAndSignedChanges) {
  EXPECT_EQ(FormatMetric(0.19859203842690953), "0.1986");
  EXPECT_EQ(FormatMetric(2370753), "2,370,753");
  EXPECT_EQ(FormatMetric(2370753.4), "2,371,000");
  EXPECT_EQ(FormatMetric(json()), "-");
  EXPECT_EQ(FormatMetric("stisomap"), "stisomap");
  EXPECT_EQ(FormatMetric(true), "true");
  EXPECT_EQ(FormatChange(0.1986, 0.215), "+0.0164");
  EXPECT_EQ(FormatChange(3, 2), "-1");
  EXPECT_EQ(FormatChange(2, 3), "+1");
  EXPECT_EQ(FormatChange(0.5, 0.5), "0");
  // A small change in plain digits, not an exponent.
  EXPECT_EQ(FormatChange(0.1986, 0.1986 + 1.065e-06), "+0.000001065");
  EXPECT_EQ(FormatChange(2370753, 2370000), "-753");
  EXPECT_EQ(FormatChange(1000, 3500), "+2,500");
  EXPECT_EQ(FormatChange(json(), 3), "");
  EXPECT_EQ(FormatChange("a", "b"), "");
}

RunSnapshot Snapshot(const std::string& id, int k, double isomap_r2, int elbow) {
  RunSnapshot run;
  run.run_id = id;
  run.record = {{"dataset", "/data/planar-slot"},
                {"status", "ok"},
                {"params", {{"neighbours.k", k}, {"denoise.smoother", "whittaker"}}},
                {"stages", json::array()}};
  run.summary = Summary(isomap_r2, elbow);
  run.report_key = "k";
  return run;
}

TEST(RunDiffText, ShowsTheChangedParameterAndTheMetricsThatMovedSideBySide) {
  const std::string text =
      RunDiffText(Snapshot("20260101T000000000Z-1", 8, 0.1986, 2),
                  Snapshot("20260102T000000000Z-2", 10, 0.215, 3), false);
  EXPECT_NE(text.find("a: run 20260101T000000000Z-1 (/data/planar-slot)"), std::string::npos)
      << text;
  EXPECT_NE(text.find("neighbours.k  8  10"), std::string::npos) << text;
  EXPECT_EQ(text.find("denoise.smoother"), std::string::npos) << text;
  EXPECT_NE(text.find("residual_variance.isomap.R(2)  0.1986  0.215  +0.0164"), std::string::npos)
      << text;
  EXPECT_NE(text.find("elbow.isomap"), std::string::npos) << text;
  EXPECT_EQ(text.find("elbow.svd"), std::string::npos) << text;
}

TEST(RunDiffText, SaysWhyMetricsAreNotComparedWhenAReportIsGone) {
  RunSnapshot gone = Snapshot("20260101T000000000Z-1", 8, 0.1986, 2);
  gone.summary.reset();
  gone.summary_problem = "its report is no longer in the store";
  const std::string text = RunDiffText(gone, Snapshot("20260102T000000000Z-2", 8, 0.1986, 2), false);
  EXPECT_NE(text.find("parameters: none differ"), std::string::npos) << text;
  EXPECT_NE(text.find("metrics: not compared: 20260101T000000000Z-1: its report is no longer"),
            std::string::npos)
      << text;
  const json j = RunDiffJson(gone, Snapshot("20260102T000000000Z-2", 8, 0.1986, 2), false);
  EXPECT_TRUE(j.at("metrics").is_null());
  EXPECT_TRUE(j.at("params").empty());
}

TEST(RunDiffJson, GivesBothValuesAndTheChangeOfEveryMovedMetric) {
  const json j = RunDiffJson(Snapshot("A", 8, 0.1986, 2), Snapshot("B", 10, 0.215, 3), false);
  EXPECT_EQ(j.at("params").at("neighbours.k").at("a"), 8);
  EXPECT_EQ(j.at("params").at("neighbours.k").at("b"), 10);
  const json& r2 = j.at("metrics").at("residual_variance.isomap.R(2)");
  EXPECT_DOUBLE_EQ(r2.at("change").get<double>(), 0.215 - 0.1986);
  EXPECT_EQ(j.at("metrics").at("elbow.isomap").at("change"), 1.0);
}

TEST(ComparisonHtml, NamesThePreviousRunItsChangedParametersAndMovedMetrics) {
  const std::string first = ComparisonHtml(std::nullopt, json::object(), Summary(0.2, 2));
  EXPECT_NE(first.find("Compared with the previous run"), std::string::npos);
  EXPECT_NE(first.find("first report"), std::string::npos) << first;
  RunSnapshot previous = Snapshot("20260101T000000000Z-1", 8, 0.1986, 2);
  previous.record["params"]["report.title"] = "<b>";
  const std::string html =
      ComparisonHtml(previous, {{"neighbours.k", 10}, {"denoise.smoother", "whittaker"}},
                     Summary(0.215, 3));
  EXPECT_NE(html.find("20260101T000000000Z-1"), std::string::npos);
  EXPECT_NE(html.find("neighbours.k"), std::string::npos);
  EXPECT_NE(html.find("residual_variance.isomap.R(2)"), std::string::npos);
  EXPECT_NE(html.find("+0.0164"), std::string::npos);
  EXPECT_EQ(html.find("<b>"), std::string::npos) << "values are escaped";
  EXPECT_EQ(html.find("<html"), std::string::npos) << "a fragment, not a page";
}

}  // namespace
}  // namespace demoplan
