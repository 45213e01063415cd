// No crash, no unbounded memory, the right exit code: inputs that once
// segfaulted or took gigabytes end as exit 2 naming the input and the
// limit, or load correctly.
#include <sys/resource.h>
#include <sys/stat.h>

#include <thread>

#include <gmock/gmock.h>

#include "common/error.h"
#include "robot/robot_model.h"
#include "testing/hostile_fixture.h"

namespace demoplan::testing {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

class Limits : public ScratchTest {
 protected:
  Outcome RunUntil(const std::string& until, const std::string& extra = "",
                   const fs::path& dataset = {}) {
    // Memory is capped, so that a regression shows as a failure rather than
    // as a machine that swaps.
    return Shell("ulimit -v 3000000; cd " + std::string(DEMOPLAN_SOURCE_DIR) + " && " +
                     DEMOPLAN_BINARY + " run --quiet --until " + until + " --dataset " +
                     Quote(dataset.empty() ? root_ / "d" : dataset) + " --workdir " +
                     Quote(root_ / "w") + " " + extra,
                 180);
  }
};

std::string ChainUrdf(int links) {
  std::string xml = "<robot name=\"chain\">\n<link name=\"l0\"/>\n";
  for (int i = 1; i < links; ++i) {
    xml += "<link name=\"l" + std::to_string(i) + "\"/><joint name=\"j" + std::to_string(i) +
           "\" type=\"revolute\"><parent link=\"l" + std::to_string(i - 1) +
           "\"/><child link=\"l" + std::to_string(i) +
           "\"/><origin xyz=\"0 0 0.01\"/><axis xyz=\"0 0 1\"/>"
           "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n";
  }
  return xml + "</robot>\n";
}

TEST_F(Limits, ChainOfFortyThousandLinksLoadsWithoutOverflowingTheStack) {
  // A walk that recursed once per link would overflow a thread's 8 MB stack.
  const std::string xml = ChainUrdf(40000);
  RobotModel model;
  std::thread walker([&] { model = RobotModel::FromString(xml, root_.string(), "chain.urdf"); });
  walker.join();
  ASSERT_EQ(model.link_names().size(), 40000u);
  EXPECT_EQ(model.dof(), 39999);
  EXPECT_EQ(model.link_names().back(), "l39999");
  // Links in tree order: every parent before its child.
  for (std::size_t l = 1; l < model.link_names().size(); ++l) {
    EXPECT_EQ(model.link_names()[l], "l" + std::to_string(l));
  }
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.dof());
  EXPECT_NEAR(model.LinkPoses(q).back().translation().z(), 0.01 * 39999, 1e-6);
}

TEST_F(Limits, BranchingTreeKeepsTheDepthFirstJointOrder) {
  // base -> a -> a1, base -> b: depth first, a's subtree before b.
  const std::string xml =
      "<robot name=\"t\"><link name=\"base\"/><link name=\"a\"/><link name=\"a1\"/><link name=\"b\"/>"
      "<joint name=\"ja\" type=\"revolute\"><parent link=\"base\"/><child link=\"a\"/>"
      "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>"
      "<joint name=\"jb\" type=\"prismatic\"><parent link=\"base\"/><child link=\"b\"/>"
      "<limit lower=\"0\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>"
      "<joint name=\"ja1\" type=\"continuous\"><parent link=\"a\"/><child link=\"a1\"/></joint>"
      "</robot>";
  const RobotModel model = RobotModel::FromString(xml, root_.string(), "t.urdf");
  EXPECT_EQ(model.link_names(), (std::vector<std::string>{"base", "a", "a1", "b"}));
  EXPECT_EQ(model.joint_names(), (std::vector<std::string>{"ja", "ja1", "jb"}));
}

TEST_F(Limits, MeshLargerThanTheLimitIsRefusedBeforeReading) {
  fs::create_directories(root_ / "robot" / "meshes");
  Shell("truncate -s 100M " + Quote(root_ / "robot" / "meshes" / "big.stl"));
  const std::string xml =
      "<robot name=\"m\"><link name=\"base\"><collision><geometry><mesh filename=\"meshes/big.stl\"/>"
      "</geometry></collision></link></robot>";
  RobotLoadOptions options;
  options.mesh_limit_name = "safeset.max_mesh_mb = 25";
  EXPECT_THAT([&] { RobotModel::FromString(xml, (root_ / "robot").string(), "m.urdf", options); },
              ThrowsMessage<InputError>(AllOf(HasSubstr("safeset.max_mesh_mb = 25"), HasSubstr("big.stl"))));
}

TEST_F(Limits, MeshOutsideTheAllowedFoldersIsRefused) {
  const std::string xml =
      "<robot name=\"m\"><link name=\"base\"><collision><geometry><mesh filename=\"/etc/passwd\"/>"
      "</geometry></collision></link></robot>";
  RobotLoadOptions options;
  options.roots = {root_.string()};
  EXPECT_THAT([&] { RobotModel::FromString(xml, root_.string(), "m.urdf", options); },
              ThrowsMessage<InputError>(AllOf(HasSubstr("/etc/passwd"), HasSubstr("outside"))));
  options.roots.clear();
  const std::string fifo_xml =
      "<robot name=\"m\"><link name=\"base\"><collision><geometry><mesh filename=\"pipe.stl\"/>"
      "</geometry></collision></link></robot>";
  ASSERT_EQ(::mkfifo((root_ / "pipe.stl").c_str(), 0644), 0);
  EXPECT_THROW(RobotModel::FromString(fifo_xml, root_.string(), "m.urdf", options), InputError);
}

TEST_F(Limits, ResamplingAMegahertzIsRefusedNamingTheLimit) {
  WriteDataset(root_ / "d", {"s0.csv", "s1.csv"});
  // 10 s of samples: 10^7 at 1 MHz.
  WriteText(root_ / "d" / "s0.csv", SessionCsv(500, 0.0));
  const Outcome o = RunUntil("denoise", "--set denoise.resample_hz=1000000");
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_NE(o.output.find("denoise.max_samples = 1,000,000"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("s0"), std::string::npos) << o.output;
}

TEST_F(Limits, TimeStampGapOfAMillionSecondsIsRefusedNamingTheLimit) {
  WriteDataset(root_ / "d", {"s0.csv", "s1.csv"});
  // Motion, a gap of 10^6 s, motion again.
  std::string csv = SessionCsv(60, 1.0);
  for (int i = 0; i < 60; ++i) {
    csv += std::to_string(1e6 + i * 0.02) + "," + std::to_string(std::sin(i * 0.05)) + "," +
           std::to_string(std::cos(i * 0.05)) + "\n";
  }
  WriteText(root_ / "d" / "s1.csv", csv);
  const Outcome o = RunUntil("denoise");
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_NE(o.output.find("denoise.max_samples"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("s1"), std::string::npos) << o.output;
}

TEST_F(Limits, ConstantSamplesAreExitTwoWithAClearMessage) {
  WriteDataset(root_ / "d", {"s0.csv", "s1.csv", "s2.csv"});
  for (const char* f : {"s0.csv", "s1.csv", "s2.csv"}) {
    std::string csv = "time,j1,j2\n";
    for (int i = 0; i < 60; ++i) csv += std::to_string(i * 0.02) + ",0.5,0.25\n";
    WriteText(root_ / "d" / f, csv);
  }
  const Outcome o = RunUntil("residual");
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_EQ(o.output.find("internal error"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("constant"), std::string::npos) << o.output;
}

TEST_F(Limits, GridsBeyondSixteenMillionCellsAreRefused) {
  WriteDataset(root_ / "d", {"s0.csv", "s1.csv"});
  const Outcome o = RunUntil("ingest", "--set safeset.max_cells=70000000");
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_NE(o.output.find("safeset.max_cells"), std::string::npos) << o.output;
}

}  // namespace
}  // namespace demoplan::testing
