#include "stages/ingest/ingest.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <hdf5.h>

#include "common/error.h"
#include "stages/ingest/ingest_test_support.h"

namespace demoplan {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

namespace fs = std::filesystem;

const std::string kSource = DEMOPLAN_SOURCE_DIR;

using testing::Dataset;
using testing::IngestError;

std::string Csv(int rows, double t0 = 0.0, double dt = 0.01,
                const std::string& header = "time,a,b") {
  std::string text = header + "\n";
  for (int i = 0; i < rows; ++i) {
    char line[128];
    std::snprintf(line, sizeof line, "%.3f,%.4f,%.4f\n", t0 + i * dt, 0.01 * i, -0.02 * i);
    text += line;
  }
  return text;
}

const char* kTwoSessions =
    "  - {file: s1.csv, demonstrator: alice, skill: experienced, task: reach}\n"
    "  - {file: s2.csv, demonstrator: bob, skill: inexperienced}\n";

TEST(Ingest, ReadsCsvSessionsWithTheirMetadata) {
  Dataset d;
  d.Manifest(kTwoSessions, "task: touch\n");
  d.Write("s1.csv", Csv(20, 5.0));
  d.Write("s2.csv", Csv(30, 0.0, 0.02, "time,b,a"));
  const Trajectories t = IngestDataset(d.dir(), {}, SilentReporter());
  EXPECT_EQ(t.dataset_name, "toy");
  ASSERT_EQ(t.sessions.size(), 2u);
  EXPECT_EQ(t.channel_names, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(t.channel_units, (std::vector<std::string>{"rad", "rad"}));
  EXPECT_EQ(t.sessions[0].demonstrator, "alice");
  EXPECT_EQ(t.sessions[0].skill, "experienced");
  EXPECT_EQ(t.sessions[0].task, "reach");
  EXPECT_EQ(t.sessions[1].task, "touch");  // the manifest's default
  EXPECT_EQ(t.sessions[0].id, "s1");
  EXPECT_EQ(t.sessions[0].q.rows(), 20);
  // Times start at 0.
  EXPECT_DOUBLE_EQ(t.sessions[0].time_s[0], 0.0);
  EXPECT_NEAR(t.sessions[0].time_s[19], 0.19, 1e-12);
  // s2 names its columns b, a: they come back in the manifest's order.
  EXPECT_NEAR(t.sessions[1].q(10, 0), -0.2, 1e-12);
  EXPECT_NEAR(t.sessions[1].q(10, 1), 0.1, 1e-12);
  // Without a robot model there are no limits.
  EXPECT_TRUE(std::isnan(t.lower[0]));
  EXPECT_EQ(t.robot_urdf, "");
  EXPECT_CONTAINS(t.summary, "read 2 sessions from 2 demonstrators: 50 samples");
}

TEST(Ingest, ArtifactRoundTrips) {
  Dataset d;
  d.Manifest(kTwoSessions);
  d.Write("s1.csv", Csv(20));
  d.Write("s2.csv", Csv(30));
  const Trajectories t = IngestDataset(d.dir(), {}, SilentReporter());
  const Trajectories back = Trajectories::FromArtifact(t.ToArtifact());
  EXPECT_EQ(back.sessions.size(), 2u);
  EXPECT_EQ(back.sessions[1].demonstrator, "bob");
  EXPECT_EQ(back.Stacked(), t.Stacked());
}

TEST(Ingest, ChannelsMayComeFromTheFirstSession) {
  Dataset d;
  d.Write("dataset.yaml", std::string("name: toy\nsessions:\n") + kTwoSessions);
  d.Write("s1.csv", Csv(20));
  d.Write("s2.csv", Csv(20));
  const Trajectories t = IngestDataset(d.dir(), {}, SilentReporter());
  EXPECT_EQ(t.channel_names, (std::vector<std::string>{"a", "b"}));
}

const std::string kWam7 = kSource + "/datasets/robots/wam7/wam7.urdf";

// A dataset of the WAM with one session: `channels` as dataset.yaml writes
// them, `header` the CSV's.
void WriteWam(const Dataset& d, const std::string& channels, const std::string& header) {
  d.Write("dataset.yaml", "name: wam\nrobot_urdf: " + kWam7 + "\nchannels:" + channels +
                              "\nsessions:\n  - {file: s1.csv, demonstrator: a}\n");
  d.Write("s1.csv", Csv(20, 0, 0.01, header));
}

TEST(Ingest, JointLimitsComeFromTheRobotModel) {
  Dataset d;
  WriteWam(d, " [wam_j4, wam_j1]", "time,wam_j4,wam_j1");
  const Trajectories t = IngestDataset(d.dir(), {}, SilentReporter());
  EXPECT_EQ(t.robot_urdf, kWam7);
  EXPECT_DOUBLE_EQ(t.lower[0], -0.9);
  EXPECT_DOUBLE_EQ(t.upper[0], 3.1);
  EXPECT_DOUBLE_EQ(t.upper[1], 2.6);
  EXPECT_DOUBLE_EQ(t.velocity_limit[1], 2.0);
}

TEST(Ingest, ChannelsMapToRobotJointsByName) {
  Dataset d;
  WriteWam(d, "\n  - {name: elbow, joint: wam_j4}\n  - {name: base, joint: wam_j1}",
           "time,elbow,base");
  const Trajectories t = IngestDataset(d.dir(), {}, SilentReporter());
  EXPECT_EQ(t.channel_names, (std::vector<std::string>{"elbow", "base"}));
  EXPECT_DOUBLE_EQ(t.lower[0], -0.9);
  EXPECT_DOUBLE_EQ(t.upper[1], 2.6);
  EXPECT_EQ(t.processing["channels_are_joints"], true);
}

// --- bad input: each names the place ------------------------------------

TEST(IngestRefuses, AChannelThatNamesNoJointOfTheRobot) {
  Dataset d;
  WriteWam(d, "\n  - {name: elbow, joint: wam_j4}\n  - {name: base}", "time,elbow,base");
  EXPECT_CONTAINS(IngestError(d), d.Path("dataset.yaml") + ":5:5: channel 'base' names no joint "
                                  "of robot 'wam7' (wam7.urdf); map it with `joint: NAME`");
  d.Write("dataset.yaml", "name: wam\nchannels:\n  - {name: a, joint: j}\n  - {name: b, joint: j}\n"
                          "sessions:\n  - {file: s1.csv, demonstrator: a}\n");
  EXPECT_CONTAINS(IngestError(d), d.Path("dataset.yaml") + ":4:5: joint 'j' is read by two channels");
}

TEST(IngestRefuses, MissingDatasetFolder) {
  Dataset d;
  // A folder without dataset.yaml holding no session logs either.
  EXPECT_CONTAINS(IngestError(d), d.dir() + ": has no dataset.yaml and no session logs");
  EXPECT_THAT([&] { IngestDataset(d.Path("no/such/folder"), {}, SilentReporter()); },
              ThrowsMessage<InputError>(
                  HasSubstr(d.Path("no/such/folder") + ": dataset folder not found")));
}

TEST(IngestRefuses, MissingSessionFile) {
  Dataset d;
  d.Manifest(kTwoSessions);
  d.Write("s1.csv", Csv(20));
  const std::string e = IngestError(d);
  EXPECT_CONTAINS(e, d.Path("s2.csv") + ": session file not found");
  EXPECT_CONTAINS(e, "dataset.yaml:7");
}

TEST(IngestRefuses, MalformedYaml) {
  Dataset d;
  d.Write("dataset.yaml", "name: toy\nsessions:\n  - {file: s1.csv, demonstrator: [a\n");
  const std::string e = IngestError(d);
  EXPECT_CONTAINS(e, d.Path("dataset.yaml") + ":");
  EXPECT_CONTAINS(e, "malformed YAML");
}

TEST(IngestRefuses, ManifestFieldMissing) {
  Dataset d;
  d.Manifest("  - {file: s1.csv}\n");
  d.Write("s1.csv", Csv(20));
  const std::string e = IngestError(d);
  EXPECT_CONTAINS(e, d.Path("dataset.yaml") + ":6:5");
  EXPECT_CONTAINS(e, "sessions[0].demonstrator is missing");
}

TEST(IngestRefuses, ManifestFieldOfTheWrongType) {
  Dataset d;
  d.Manifest("  - {file: s1.csv, demonstrator: [alice, bob]}\n");
  d.Write("s1.csv", Csv(20));
  const std::string e = IngestError(d);
  EXPECT_CONTAINS(e, d.Path("dataset.yaml") + ":6:34");
  EXPECT_CONTAINS(e, "sessions[0].demonstrator must be a text value, not a list");
  d.Manifest("  {file: s1.csv}\n");
  EXPECT_CONTAINS(IngestError(d), "sessions must be a list");
  d.Manifest("  - {file: s1.csv, demonstrator: a, demo: first}\n");
  EXPECT_CONTAINS(IngestError(d), "sessions[0].demo must be a demo index");
}

TEST(Ingest, ReadsSkillLevelsAndRatings) {
  Dataset d;
  d.Manifest("  - {file: s1.csv, demonstrator: alice, skill: expert, rating: 4.5}\n"
             "  - {file: s2.csv, demonstrator: bob, skill: novice}\n",
             "skill_levels: [novice, intermediate, expert]\n");
  d.Write("s1.csv", Csv(20));
  d.Write("s2.csv", Csv(20));
  const Trajectories t = IngestDataset(d.dir(), {}, SilentReporter());
  EXPECT_EQ(t.skill_levels, (std::vector<std::string>{"novice", "intermediate", "expert"}));
  EXPECT_DOUBLE_EQ(t.sessions[0].rating, 4.5);
  EXPECT_TRUE(std::isnan(t.sessions[1].rating));
  const Trajectories back = Trajectories::FromArtifact(t.ToArtifact());
  EXPECT_EQ(back.skill_levels, t.skill_levels);
  EXPECT_DOUBLE_EQ(back.sessions[0].rating, 4.5);
  EXPECT_TRUE(std::isnan(back.sessions[1].rating));
  // Without ratings or levels the artifact holds neither.
  d.Manifest(kTwoSessions);
  const Artifact plain = IngestDataset(d.dir(), {}, SilentReporter()).ToArtifact();
  EXPECT_FALSE(plain.Has("session_rating"));
  EXPECT_FALSE(plain.meta().contains("skill_levels"));
}

TEST(IngestRefuses, BadSkillLevelsOrRating) {
  Dataset d;
  d.Write("s1.csv", Csv(20));
  d.Manifest("  - {file: s1.csv, demonstrator: a, skill: expret}\n", "skill_levels: [novice, expert]\n");
  std::string e = IngestError(d);
  EXPECT_CONTAINS(e, d.Path("dataset.yaml") + ":7:");
  EXPECT_CONTAINS(e, "sessions[0].skill 'expret' is not one of skill_levels [novice, expert]");
  d.Manifest("  - {file: s1.csv, demonstrator: a}\n", "skill_levels: [novice, novice]\n");
  EXPECT_CONTAINS(IngestError(d), "skill level 'novice' is listed twice");
  d.Manifest("  - {file: s1.csv, demonstrator: a}\n", "skill_levels: expert\n");
  EXPECT_CONTAINS(IngestError(d), "skill_levels must be a list of at least two skill labels");
  d.Manifest("  - {file: s1.csv, demonstrator: a, rating: good}\n");
  e = IngestError(d);
  EXPECT_CONTAINS(e, d.Path("dataset.yaml") + ":6:");
  EXPECT_CONTAINS(e, "sessions[0].rating must be a number, got 'good'");
  d.Manifest("  - {file: s1.csv, demonstrator: a, rating: .nan}\n");
  EXPECT_CONTAINS(IngestError(d), "sessions[0].rating must be a number");
}

TEST(IngestRefuses, UnknownChannelInCsvHeader) {
  Dataset d;
  d.Manifest(kTwoSessions);
  d.Write("s1.csv", Csv(20));
  d.Write("s2.csv", Csv(20, 0, 0.01, "time,a,c"));
  const std::string e = IngestError(d);
  EXPECT_CONTAINS(e, d.Path("s2.csv") + ":1:3");
  EXPECT_CONTAINS(e, "unknown channel 'c'");
}

TEST(IngestRefuses, RowWithTheWrongNumberOfColumns) {
  Dataset d;
  d.Manifest(kTwoSessions);
  d.Write("s1.csv", Csv(20) + "0.5,1.0\n");
  const std::string e = IngestError(d);
  EXPECT_CONTAINS(e, d.Path("s1.csv") + ":22:3");
  EXPECT_CONTAINS(e, "row has 2 columns, the header 3");
}

TEST(IngestRefuses, NonNumericValue) {
  Dataset d;
  d.Manifest(kTwoSessions);
  d.Write("s1.csv", "time,a,b\n0,1,2\n0.1,1,x2\n" + Csv(20, 1.0).substr(9));
  const std::string e = IngestError(d);
  EXPECT_CONTAINS(e, d.Path("s1.csv") + ":3:3");
  EXPECT_CONTAINS(e, "'x2' is not a number");
}

// More sessions than are read ahead at once: read in manifest order, and of
// several bad ones the first in the manifest is the one named.
TEST(IngestRefuses, TheFirstBadSessionOfMany) {
  Dataset d;
  std::string sessions;
  for (int i = 0; i < 150; ++i) {
    const std::string name = "s" + std::to_string(i) + ".csv";
    // Session 40's entry lacks its demonstrator; sessions 100 and 70 have
    // bad values (70 comes first).
    sessions += "  - {file: " + name + (i == 40 ? "" : ", demonstrator: p" + std::to_string(i % 7)) + "}\n";
    d.Write(name, i == 100 || i == 70 ? "time,a,b\n0,1,2\n0.1,1,x" + std::to_string(i) + "\n" + Csv(20, 1.0).substr(9)
                                      : Csv(20 + i, 0.0));
  }
  d.Manifest(sessions);
  std::string e = IngestError(d);
  EXPECT_CONTAINS(e, "demonstrator is missing");
  sessions.clear();
  for (int i = 0; i < 150; ++i) {
    sessions += "  - {file: s" + std::to_string(i) + ".csv, demonstrator: p" + std::to_string(i % 7) + "}\n";
  }
  d.Manifest(sessions);
  e = IngestError(d);
  EXPECT_CONTAINS(e, d.Path("s70.csv") + ":3:3");
  EXPECT_CONTAINS(e, "'x70' is not a number");
  // Good: every session, in order, with its own length.
  d.Write("s70.csv", Csv(90, 0.0));
  d.Write("s100.csv", Csv(120, 0.0));
  const Trajectories t = IngestDataset(d.dir(), {}, SilentReporter());
  ASSERT_EQ(t.sessions.size(), 150u);
  for (int i = 0; i < 150; ++i) {
    EXPECT_EQ(t.sessions[i].id, "s" + std::to_string(i));
    EXPECT_EQ(t.sessions[i].q.rows(), 20 + i);
    EXPECT_EQ(t.sessions[i].demonstrator, "p" + std::to_string(i % 7));
  }
}

TEST(IngestRefuses, NaNOrInf) {
  Dataset d;
  d.Manifest(kTwoSessions);
  d.Write("s1.csv", "time,a,b\n0,1,2\n0.1,nan,2\n");
  std::string e = IngestError(d);
  EXPECT_CONTAINS(e, d.Path("s1.csv") + ":3:2");
  EXPECT_CONTAINS(e, "NaN in column 'a'");
  d.Write("s1.csv", "time,a,b\n0,1,2\n0.1,1,-inf\n");
  e = IngestError(d);
  EXPECT_CONTAINS(e, d.Path("s1.csv") + ":3:3");
  EXPECT_CONTAINS(e, "infinite value in column 'b'");
}

TEST(IngestRefuses, NonMonotonicTimeStamps) {
  Dataset d;
  d.Manifest(kTwoSessions);
  d.Write("s1.csv", "time,a,b\n0,1,2\n0.2,1,2\n0.1,1,2\n");
  const std::string e = IngestError(d);
  EXPECT_CONTAINS(e, d.Path("s1.csv") + ":4:1");
  EXPECT_CONTAINS(e, "time stamps go backwards: 0.1 after 0.2");
}

TEST(IngestRefuses, DuplicateTimeStamps) {
  Dataset d;
  d.Manifest(kTwoSessions);
  d.Write("s1.csv", "time,a,b\n0,1,2\n0.1,1,2\n0.1,1,3\n");
  const std::string e = IngestError(d);
  EXPECT_CONTAINS(e, d.Path("s1.csv") + ":4:1");
  EXPECT_CONTAINS(e, "duplicate time stamp 0.1");
}

TEST(IngestRefuses, SessionShorterThanTheMinimum) {
  Dataset d;
  d.Manifest(kTwoSessions);
  d.Write("s1.csv", Csv(20));
  d.Write("s2.csv", Csv(5));
  const std::string e = IngestError(d);
  EXPECT_CONTAINS(e, d.Path("s2.csv") + ": session has 5 samples, fewer than ingest.min_samples = 10");
  IngestOptions fewer;
  fewer.min_samples = 5;
  EXPECT_EQ(IngestError(d, fewer), "");
}

TEST(IngestRefuses, NoSessions) {
  Dataset d;
  d.Manifest("  []\n");
  EXPECT_CONTAINS(IngestError(d), "no sessions: the list is empty");
  d.Write("dataset.yaml", "name: toy\n");
  EXPECT_CONTAINS(IngestError(d), d.Path("dataset.yaml") + ": no sessions");
}

TEST(IngestRefuses, ValuesOutsideTheJointLimitsOrWarns) {
  Dataset d;
  const std::string urdf = kSource + "/datasets/robots/wam7/wam7.urdf";
  d.Write("dataset.yaml", "name: wam\nrobot_urdf: " + urdf +
                              "\nchannels: [wam_j1, wam_j4]\nsessions:\n  - {file: s1.csv, "
                              "demonstrator: a}\n");
  // wam_j4's lower limit is -0.9: -0.92 is within the tolerance, -1.0 not.
  d.Write("s1.csv", Csv(20, 0, 0.01, "time,wam_j1,wam_j4") + "0.3,0,-0.92\n0.31,0,-1.0\n");
  const std::string e = IngestError(d);
  EXPECT_CONTAINS(e, d.Path("s1.csv") + ":23:3");
  EXPECT_CONTAINS(e, "wam_j4 = -1 is outside its joint limits [-0.9, 3.1] by 0.1");
  IngestOptions warn;
  warn.limit_violation = "warn";
  struct Collect : Reporter {
    std::vector<std::string> warnings;
    void Warn(std::string_view m) override { warnings.emplace_back(m); }
  } reporter;
  const Trajectories t = IngestDataset(d.dir(), warn, reporter);
  EXPECT_EQ(t.processing["limit_violations"], 1);
  ASSERT_EQ(reporter.warnings.size(), 1u);
  EXPECT_CONTAINS(reporter.warnings[0], "wam_j4 = -1");
}

TEST(IngestRefuses, ChannelSetsThatDifferBetweenSessions) {
  Dataset d;
  d.Write("dataset.yaml", std::string("name: toy\nsessions:\n") + kTwoSessions);
  d.Write("s1.csv", Csv(20));
  d.Write("s2.csv", Csv(20, 0, 0.01, "time,a,c"));
  std::string e = IngestError(d);
  EXPECT_CONTAINS(e, d.Path("s2.csv") + ":1:3");
  EXPECT_CONTAINS(e, "channel sets differ between sessions: 'c' is not in " + d.Path("s1.csv"));
  // With declared channels, a session lacking one is refused as well.
  d.Manifest(kTwoSessions);
  std::string only_a = "time,a\n";
  for (int i = 0; i < 20; ++i) only_a += std::to_string(0.01 * i) + ",0\n";
  d.Write("s2.csv", only_a);
  e = IngestError(d);
  EXPECT_CONTAINS(e, d.Path("s2.csv") + ":1");
  EXPECT_CONTAINS(e, "this session lacks 'b'");
}

TEST(IngestRefuses, EmptyFile) {
  Dataset d;
  d.Manifest(kTwoSessions);
  d.Write("s1.csv", "");
  EXPECT_CONTAINS(IngestError(d), d.Path("s1.csv") + ": empty file");
  d.Write("dataset.yaml", "");
  EXPECT_CONTAINS(IngestError(d), d.Path("dataset.yaml") + ": empty file");
}

TEST(IngestRefuses, FileThatIsNotText) {
  Dataset d;
  d.Manifest(kTwoSessions);
  d.Write("s1.csv", std::string("time,a,b\n0,1,2\n\x01\x02\x00\x7f", 19));
  const std::string e = IngestError(d);
  EXPECT_CONTAINS(e, d.Path("s1.csv") + ":3");
  EXPECT_CONTAINS(e, "not a text file (binary byte 0x01 at offset 15)");
  d.Write("dataset.yaml", std::string("name: \x00\x01", 8));
  EXPECT_CONTAINS(IngestError(d), "not a text file");
}

// --- HDF5 sessions ------------------------------------------------------

void WriteHdf5(const std::string& path,
               const std::function<void(hid_t file)>& fill) {
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  fill(file);
  H5Fclose(file);
}

void PutMatrix(hid_t file, const std::string& name, const Eigen::MatrixXd& m) {
  const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  hsize_t dims[2] = {static_cast<hsize_t>(m.rows()), static_cast<hsize_t>(m.cols())};
  const hid_t space = H5Screate_simple(2, dims, nullptr);
  const hid_t ds = H5Dcreate2(file, name.c_str(), H5T_IEEE_F64LE, space, lcpl, H5P_DEFAULT,
                              H5P_DEFAULT);
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> row_major = m;
  H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, row_major.data());
  H5Dclose(ds);
  H5Sclose(space);
  H5Pclose(lcpl);
}

Eigen::MatrixXd Ramp(int rows, double scale) {
  Eigen::MatrixXd m(rows, 2);
  for (int i = 0; i < rows; ++i) m.row(i) << scale * i, -scale * i;
  return m;
}

TEST(Ingest, ReadsHdf5SessionsInTheRobotLearningLayout) {
  Dataset d;
  d.Manifest("  - {file: demos.hdf5, demonstrator: alice}\n"
             "  - {file: demos.hdf5, demonstrator: bob, demo: 2, id: bob_take}\n");
  WriteHdf5(d.Path("demos.hdf5"), [](hid_t f) {
    PutMatrix(f, "data/demo_0/obs/joint_pos", Ramp(15, 0.1));
    PutMatrix(f, "data/demo_1/obs/joint_pos", Ramp(12, 0.2));
    PutMatrix(f, "data/demo_2/obs/joint_pos", Ramp(11, 0.3));
    PutMatrix(f, "data/demo_2/obs/other", Ramp(11, 0.3));
  });
  const Trajectories t = IngestDataset(d.dir(), {}, SilentReporter());
  ASSERT_EQ(t.sessions.size(), 4u);
  EXPECT_EQ(t.sessions[0].id, "demos/demo_0");
  EXPECT_EQ(t.sessions[2].id, "demos/demo_2");
  EXPECT_EQ(t.sessions[3].id, "bob_take");
  EXPECT_EQ(t.sessions[3].demonstrator, "bob");
  EXPECT_EQ(t.sessions[1].q.rows(), 12);
  EXPECT_NEAR(t.sessions[1].q(3, 1), -0.6, 1e-12);
  // Uniform at ingest.hdf5_rate_hz = 20 Hz.
  EXPECT_NEAR(t.sessions[0].time_s[14], 0.7, 1e-12);

  IngestOptions other;
  other.hdf5_key = "other";
  d.Manifest("  - {file: demos.hdf5, demonstrator: bob, demo: 2}\n");
  EXPECT_EQ(IngestDataset(d.dir(), other, SilentReporter()).sessions.size(), 1u);
}

TEST(Ingest, ReadsHdf5TimeStampsWhenNamed) {
  Dataset d;
  d.Manifest("  - {file: demos.h5, demonstrator: alice}\n");
  WriteHdf5(d.Path("demos.h5"), [](hid_t f) {
    PutMatrix(f, "data/demo_0/obs/joint_pos", Ramp(12, 0.1));
    Eigen::MatrixXd t(12, 1);
    for (int i = 0; i < 12; ++i) t(i, 0) = 100 + 0.004 * i;
    PutMatrix(f, "data/demo_0/obs/timestamp", t);
  });
  IngestOptions options;
  options.hdf5_time_key = "timestamp";
  const Trajectories t = IngestDataset(d.dir(), options, SilentReporter());
  EXPECT_NEAR(t.sessions[0].time_s[11], 0.044, 1e-12);
}

TEST(IngestRefuses, MissingHdf5Key) {
  Dataset d;
  d.Manifest("  - {file: demos.hdf5, demonstrator: alice}\n");
  WriteHdf5(d.Path("demos.hdf5"), [](hid_t f) {
    PutMatrix(f, "data/demo_0/obs/eef_pos", Ramp(15, 0.1));
  });
  IngestOptions named;
  named.hdf5_key = "joint_pos";
  const std::string e = IngestError(d, named);
  EXPECT_CONTAINS(e, d.Path("demos.hdf5") + ":data/demo_0/obs/joint_pos");
  EXPECT_CONTAINS(e, "missing HDF5 key 'joint_pos' (ingest.hdf5_key); data/demo_0/obs holds: eef_pos");
  // The default tries the common names and says which.
  const std::string automatic = IngestError(d);
  EXPECT_CONTAINS(automatic, d.Path("demos.hdf5") + ":data/demo_0/obs: holds none of the joint-position "
                             "keys ingest.hdf5_key = auto tries (robot0_joint_pos, joint_pos");
  EXPECT_CONTAINS(automatic, "it holds: eef_pos; name the one to read with --set ingest.hdf5_key=KEY");
}

TEST(IngestRefuses, NanInAnHdf5Session) {
  Dataset d;
  d.Manifest("  - {file: demos.hdf5, demonstrator: alice}\n");
  WriteHdf5(d.Path("demos.hdf5"), [](hid_t f) {
    Eigen::MatrixXd m = Ramp(15, 0.1);
    m(4, 1) = std::nan("");
    PutMatrix(f, "data/demo_0/obs/joint_pos", m);
  });
  EXPECT_CONTAINS(IngestError(d), d.Path("demos.hdf5") + ":data/demo_0/obs/joint_pos:5:2: NaN");
}

TEST(IngestRefuses, EmptyOrBogusHdf5File) {
  Dataset d;
  d.Manifest("  - {file: demos.hdf5, demonstrator: alice}\n");
  d.Write("demos.hdf5", "");
  EXPECT_CONTAINS(IngestError(d), d.Path("demos.hdf5") + ": empty file");
  d.Write("demos.hdf5", "time,a,b\n");
  EXPECT_CONTAINS(IngestError(d), d.Path("demos.hdf5") + ": session file is not an HDF5 file");
}

TEST(IngestRefuses, HdfFileNamedCsv) {
  Dataset d;
  d.Manifest("  - {file: s1.csv, demonstrator: alice}\n");
  WriteHdf5(d.Path("s1.csv"), [](hid_t f) { PutMatrix(f, "data/demo_0/obs/joint_pos", Ramp(15, 0.1)); });
  EXPECT_CONTAINS(IngestError(d), d.Path("s1.csv") + ": not a text file: it is HDF5");
}

}  // namespace
}  // namespace demoplan
