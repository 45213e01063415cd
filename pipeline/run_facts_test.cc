#include "pipeline/run_facts.h"

#include <gtest/gtest.h>

namespace demoplan {
namespace {

nlohmann::json Record() {
  return {{"run_id", "20261215T032003789Z-6586"},
          {"started", "2026-12-15T03:20:03Z"},
          {"finished", "2026-12-15T03:20:19Z"},
          {"dataset", "/data/wam-touch3"},
          {"set", {"neighbours.k=10", "plan.policy=refuse"}},
          {"stages",
           {{{"name", "ingest"},
             {"key", "68c9bca418ce152cffff"},
             {"content_hash", "0ea18ce0459b124f5787"},
             {"reused", false},
             {"seconds", 0.18},
             {"files", {{"a.csv", "1"}, {"dataset.yaml", "2"}}},
             {"summary", "read 12 sessions"}},
            {{"name", "denoise"}, {"key", "k2"}}}}};
}

const std::string kPage =
    "<h1>r</h1>\n<h2 id=\"provenance\">Parameters and provenance</h2>\n<table>"
    "<tr><td>neighbours.k</td><td data-param=\"neighbours.k\"><strong>changed</strong></td></tr>"
    "<tr><td>plan.policy</td><td data-param=\"plan.policy\"></td></tr>"
    "<tr><td>embed.dims</td><td data-param=\"embed.dims\">default</td></tr></table>\n";

TEST(RunFacts, TheRunsFactsOpenTheProvenanceSection) {
  const std::string html = WithRunFacts(kPage, Record());
  const std::size_t heading = html.find("Parameters and provenance</h2>\n");
  const std::size_t table = html.find("<table class=\"run\">");
  ASSERT_NE(table, std::string::npos);
  EXPECT_EQ(table, heading + std::string("Parameters and provenance</h2>\n").size());
  for (const char* fact : {"20261215T032003789Z-6586", "2026-12-15T03:20:03Z to 2026-12-15T03:20:19Z",
                           "/data/wam-touch3", "0ea18ce0459b124f (content hash", "2 files read",
                           "computed, key 68c9bca418ce152c, 0.18 s: read 12 sessions",
                           "neighbours.k=10, plan.policy=refuse"}) {
    EXPECT_NE(html.find(fact), std::string::npos) << fact;
  }
}

TEST(RunFacts, ParametersGivenWithSetAreMarkedAndNoOthers) {
  const std::string html = WithRunFacts(kPage, Record());
  EXPECT_NE(html.find("<td data-param=\"neighbours.k\"><strong>--set</strong>; <strong>changed</strong></td>"),
            std::string::npos);
  EXPECT_NE(html.find("<td data-param=\"plan.policy\"><strong>--set</strong></td>"), std::string::npos);
  EXPECT_NE(html.find("<td data-param=\"embed.dims\">default</td>"), std::string::npos);
}

TEST(RunFacts, OlderRecordsAndPagesWithoutTheSectionAreHandled) {
  nlohmann::json old = Record();
  old.erase("set");
  EXPECT_NE(WithRunFacts(kPage, old).find("not recorded by this run"), std::string::npos);
  const std::string no_section = "<h1>r</h1>\n<p>x</p>\n";
  EXPECT_EQ(WithRunFacts(no_section, Record()), no_section);
}

}  // namespace
}  // namespace demoplan
