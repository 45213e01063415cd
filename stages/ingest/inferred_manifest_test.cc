// Datasets without dataset.yaml: a folder of CSVs, one HDF5 file, one bag.

#include <algorithm>
#include <string>

#include <gtest/gtest.h>

#include "stages/ingest/ingest.h"
#include "stages/ingest/ingest_test_support.h"

namespace demoplan {
namespace {

using testing::Dataset;
using testing::IngestError;

std::string Csv(int rows, double scale, const std::string& header = "time,q1,q2") {
  std::string text = header + "\n";
  for (int i = 0; i < rows; ++i) {
    text += std::to_string(0.01 * i) + "," + std::to_string(scale * i) + "," +
            std::to_string(-scale * i) + "\n";
  }
  return text;
}

TEST(InferredManifest, AFolderOfCsvsIsOneSessionPerFile) {
  Dataset d;
  d.Write("alice_1.csv", Csv(20, 0.1));
  d.Write("alice_2.csv", Csv(25, 0.2));
  std::string semicolons = Csv(30, 0.3, "\"time\";\"q1\";\"q2\"");
  std::replace(semicolons.begin(), semicolons.end(), ',', ';');
  d.Write("logs/bob_1.csv", semicolons);
  d.Write("notes.txt", "not a session");
  d.Write(".hidden/x.csv", "junk");
  // Default: one demonstrator per file.
  Trajectories t = IngestDataset(d.dir(), {}, SilentReporter());
  ASSERT_EQ(t.sessions.size(), 3u);
  EXPECT_EQ(t.channel_names, (std::vector<std::string>{"q1", "q2"}));
  EXPECT_EQ(t.processing["demonstrators"], 3);
  EXPECT_EQ(t.sessions[2].id, "bob_1");
  EXPECT_EQ(t.sessions[2].file, "logs/bob_1.csv");
  EXPECT_NEAR(t.sessions[2].q(29, 1), -0.3 * 29, 1e-6);
  // A pattern's first group names the demonstrator.
  IngestOptions options;
  options.demonstrator_pattern = "^([a-z]+)_";
  t = IngestDataset(d.dir(), options, SilentReporter());
  EXPECT_EQ(t.processing["demonstrators"], 2);
  EXPECT_EQ(t.sessions[1].demonstrator, "alice");
  EXPECT_EQ(t.sessions[2].demonstrator, "bob");
  // The inferred manifest reads as a hand-written one does.
  const std::string yaml = InferredManifestYaml(d.dir(), options);
  EXPECT_CONTAINS(yaml, "channels: [q1, q2]");
  EXPECT_CONTAINS(yaml, "{file: logs/bob_1.csv, demonstrator: bob}");
  d.Write("dataset.yaml", yaml);
  const Trajectories written = IngestDataset(d.dir(), {}, SilentReporter());
  ASSERT_EQ(written.sessions.size(), t.sessions.size());
  for (std::size_t i = 0; i < t.sessions.size(); ++i) {
    EXPECT_EQ(written.sessions[i].q, t.sessions[i].q);
    EXPECT_EQ(written.sessions[i].demonstrator, t.sessions[i].demonstrator);
  }
  EXPECT_EQ(IngestInputFiles(d.dir(), {}).size(), 4u);  // the manifest and three sessions
}

TEST(InferredManifestRefuses, ANameThePatternMissesOrAFolderWithoutLogs) {
  Dataset d;
  d.Write("alice_1.csv", Csv(20, 0.1));
  d.Write("2.csv", Csv(20, 0.1));
  IngestOptions options;
  options.demonstrator_pattern = "^([a-z]+)_";
  EXPECT_CONTAINS(IngestError(d, options), d.Path("2.csv") + ": the file name does not match "
                                           "ingest.demonstrator_pattern = ^([a-z]+)_");
  options.demonstrator_pattern = "([a-z";
  std::string error;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_CONTAINS(error, "ingest.demonstrator_pattern = ([a-z is not a regular expression");
  // Different channels in two files: the first's header is the dataset's.
  d.Write("2.csv", Csv(20, 0.1, "time,q1,q3"));
  EXPECT_CONTAINS(IngestError(d), d.Path("alice_1.csv") + ":1:3: unknown channel 'q2': the "
                                  "inferred manifest has the first log's channels [q1, q3]");
  Dataset empty;
  empty.Write("readme.md", "nothing");
  EXPECT_CONTAINS(IngestError(empty), empty.dir() + ": has no dataset.yaml and no session logs");
}

}  // namespace
}  // namespace demoplan
