// ROS bags written by python3-rosbag (ROS's own writer) from CSV sessions:
// ingest of the bags equals ingest of the CSVs, sample for sample.

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "stages/ingest/ingest.h"
#include "stages/ingest/ingest_test_support.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;
using testing::Dataset;
using testing::IngestError;

const std::string kSource = DEMOPLAN_SOURCE_DIR;

// Writes bags from CSV sessions (read with Python's csv module, not
// demoplan's); one job per line of the file it is given: CSV, bag, and
// key=value options, tab-separated:
//   stamps=header|zero|backwards  header stamps: CSV time + 1000 s, none, or
//                                 two swapped
//   shuffle=1         each message names the joints in a random order
//   extra=NAME        each message also holds joint NAME
//   gripper=1         a gripper-only JointState after every 10th message
//   drop=NAME         messages lack joint NAME
//   type=float64      std_msgs/Float64 messages instead of JointState
//   topic=/T          the topic (default /joint_states)
//   compression=none|bz2|lz4
//   unindexed=1       the file header's index position zeroed, as a
//                     recording that did not end cleanly leaves it
//   truncate=F        the file cut to fraction F of its length
//   corrupt=FIELD     the third message written as bytes with a wrong count:
//                     FIELD name or position states 2^30 elements, or
//                     trailing adds four bytes after the last field
const char* kWriteBag = R"(
import csv, io, random, struct, sys
import rosbag, rospy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
def write(source, target, opt):
    rng = random.Random(5)
    with open(source, newline='') as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith('#')]
    names, rows = rows[0][1:], [[float(x) for x in r] for r in rows[1:]]
    topic = opt.get('topic', '/joint_states')
    bag = rosbag.Bag(target, 'w', compression=opt.get('compression', 'none'))
    stamps = [1000.0 + r[0] for r in rows]
    if opt.get('stamps') == 'backwards':
        stamps[5], stamps[6] = stamps[6], stamps[5]
    for i, r in enumerate(rows):
        # The receive time lags the stamp by a transport delay.
        receive = rospy.Time.from_sec(2000.0 + r[0] + 0.0001 * (i % 3))
        if opt.get('type') == 'float64':
            bag.write(topic, Float64(r[1]), t=receive)
            continue
        m = JointState()
        if opt.get('stamps', 'header') != 'zero':
            m.header.stamp = rospy.Time.from_sec(stamps[i])
        joints = list(zip(names, r[1:]))
        if 'extra' in opt:
            joints.append((opt['extra'], 0.5))
        if 'drop' in opt:
            joints = [j for j in joints if j[0] != opt['drop']]
        if opt.get('shuffle') == '1':
            rng.shuffle(joints)
        m.name = [j[0] for j in joints]
        m.position = [j[1] for j in joints]
        m.velocity = [0.0] * len(joints)
        if 'corrupt' in opt and i == 2:
            raw = io.BytesIO()
            m.serialize(raw)
            data = bytearray(raw.getvalue())
            names_at = 12 + 4 + len(m.header.frame_id)
            position_at = names_at + 4 + sum(4 + len(n) for n in m.name)
            if opt['corrupt'] == 'trailing':
                data += b'\0' * 4
            else:
                at = names_at if opt['corrupt'] == 'name' else position_at
                data[at:at + 4] = struct.pack('<I', 1 << 30)
            bag.write(topic, (m._type, bytes(data), m._md5sum, None, JointState), t=receive,
                      raw=True)
            continue
        bag.write(topic, m, t=receive)
        if opt.get('gripper') == '1' and i % 10 == 0:
            g = JointState()
            g.header.stamp = m.header.stamp
            g.name, g.position = ['finger'], [0.01]
            bag.write(topic, g, t=rospy.Time.from_sec(2000.0 + r[0] + 0.00005))
    bag.close()
    data = bytearray(open(target, 'rb').read())
    if opt.get('unindexed') == '1':
        at = data.index(b'index_pos=') + len('index_pos=')
        data[at:at + 8] = struct.pack('<Q', 0)
    if 'truncate' in opt:
        data = data[:int(len(data) * float(opt['truncate']))]
    open(target, 'wb').write(bytes(data))

# One bag per line of the jobs file: CSV, bag, options, tab-separated.
for line in open(sys.argv[1]):
    source, target, *options = line.rstrip('\n').split('\t')
    write(source, target, dict(a.split('=', 1) for a in ' '.join(options).split()))
)";

class Bags : public ::testing::Test {
 protected:
  void SetUp() override { script_ = d_.Write("write_bag.py", kWriteBag); }
  // The bag `name` written from CSV `csv` with the given options; with
  // `later`, when Flush() writes every bag asked for so far (Python and
  // rosbag start in about a second).
  void Bag(const std::string& csv, const std::string& name, const std::string& options = "",
           bool later = false) {
    jobs_ += csv + "\t" + d_.Path(name) + "\t" + options + "\n";
    if (!later) Flush();
  }
  void Flush() {
    const std::string jobs = d_.Write("bags.jobs", jobs_);
    jobs_.clear();
    ASSERT_EQ(testing::RunPython(script_, "'" + jobs + "'"), 0) << "python3-rosbag failed";
  }
  std::string jobs_;
  std::string SourceCsv(int rows) {
    std::string text = "time,a,b\n";
    for (int i = 0; i < rows; ++i) {
      text += std::to_string(0.01 * i) + "," + std::to_string(0.1 * i) + "," +
              std::to_string(-0.05 * i) + "\n";
    }
    return d_.Write("source.csv", text);
  }
  Dataset d_;
  std::string script_;
};

// The embedded wam-touch3 sessions as bags: joints named in a shuffled
// order with a gripper joint and gripper-only messages on the topic, no
// channels in the manifest (the URDF's joints, in its order, apply).
TEST_F(Bags, IngestOfBagsEqualsIngestOfTheSameSessionsAsCsv) {
  const std::string wam = kSource + "/datasets/wam-touch3";
  const Trajectories csv = IngestDataset(wam, {}, SilentReporter());
  std::string sessions;
  const char* compression[] = {"none", "bz2", "lz4"};
  int n = 0;
  for (const Session& s : csv.sessions) {
    const std::string name = s.id + ".bag";
    Bag(wam + "/" + s.file, name,
        std::string("shuffle=1 extra=gripper_joint gripper=1 compression=") + compression[n++ % 3],
        true);
    sessions += "  - {file: " + name + ", demonstrator: " + s.demonstrator + ", skill: " + s.skill +
                "}\n";
  }
  Flush();
  d_.Write("dataset.yaml", "name: wam-touch3\nrobot_urdf: " + kSource +
                               "/datasets/robots/wam7/wam7.urdf\nsessions:\n" + sessions);
  struct Notes : Reporter {
    std::vector<std::string> warnings;
    void Warn(std::string_view m) override { warnings.emplace_back(m); }
  } notes;
  const Trajectories bag = IngestDataset(d_.dir(), {}, notes);
  ASSERT_EQ(bag.sessions.size(), csv.sessions.size());
  EXPECT_EQ(bag.channel_names, csv.channel_names);
  EXPECT_EQ(bag.lower, csv.lower);
  EXPECT_EQ(bag.upper, csv.upper);
  for (std::size_t i = 0; i < csv.sessions.size(); ++i) {
    const Session& a = csv.sessions[i];
    const Session& b = bag.sessions[i];
    SCOPED_TRACE(a.id);
    EXPECT_EQ(b.id, a.id);
    EXPECT_EQ(b.demonstrator, a.demonstrator);
    EXPECT_EQ(b.skill, a.skill);
    ASSERT_EQ(b.q.rows(), a.q.rows());
    // Positions are float64 in both: equal to the bit.
    EXPECT_EQ(b.q, a.q);
    // Stamps are whole nanoseconds (rospy truncates).
    EXPECT_LT((b.time_s - a.time_s).cwiseAbs().maxCoeff(), 2e-9);
  }
  // Each bag's gripper joint is dropped, and its gripper messages skipped,
  // and the run says so.
  const auto said = [&](const std::string& part) {
    return std::count_if(notes.warnings.begin(), notes.warnings.end(),
                         [&](const std::string& w) { return w.find(part) != std::string::npos; });
  };
  EXPECT_EQ(said("dropped 1 joint the dataset does not use: gripper_joint"),
            static_cast<long>(csv.sessions.size()));
  EXPECT_EQ(said("messages holding none of the dataset's joints"),
            static_cast<long>(csv.sessions.size()));
}

TEST_F(Bags, SeveralBagsPerDemonstratorOnANamedTopic) {
  const std::string csv = SourceCsv(40);
  Bag(csv, "a1.bag", "topic=/arm/joint_states", true);
  Bag(csv, "a2.bag", "topic=/arm/joint_states extra=z", true);
  Bag(csv, "b1.bag", "topic=/other");
  d_.Manifest("  - {file: a1.bag, demonstrator: alice}\n  - {file: a2.bag, demonstrator: alice}\n"
              "  - {file: b1.bag, demonstrator: bob, topic: /other}\n",
              "topic: /arm/joint_states\n");
  const Trajectories t = IngestDataset(d_.dir(), {}, SilentReporter());
  ASSERT_EQ(t.sessions.size(), 3u);
  EXPECT_EQ(t.processing["demonstrators"], 2);
  EXPECT_EQ(t.sessions[0].q, t.sessions[1].q);
  EXPECT_EQ(t.sessions[0].q, t.sessions[2].q);
  EXPECT_NEAR(t.sessions[2].q(39, 1), -0.05 * 39, 1e-6);
}

TEST_F(Bags, ABagAloneIsADatasetWithAnInferredManifest) {
  Bag(SourceCsv(25), "take.bag", "extra=z");
  const Trajectories t = IngestDataset(d_.Path("take.bag"), {}, SilentReporter());
  ASSERT_EQ(t.sessions.size(), 1u);
  // The first message's joints, in its order.
  EXPECT_EQ(t.channel_names, (std::vector<std::string>{"a", "b", "z"}));
  EXPECT_EQ(t.sessions[0].demonstrator, "take");
  EXPECT_NEAR(t.sessions[0].q(24, 0), 0.1 * 24, 1e-6);
}

TEST_F(Bags, MissingOrBackwardStampsFallBackToReceiveTimes) {
  const std::string csv = SourceCsv(30);
  Bag(csv, "zero.bag", "stamps=zero", true);
  Bag(csv, "backwards.bag", "stamps=backwards");
  for (const std::string stamps : {"zero", "backwards"}) {
    d_.Manifest("  - {file: " + stamps + ".bag, demonstrator: alice}\n");
    struct Notes : Reporter {
      std::string said;
      void Warn(std::string_view m) override { said += std::string(m) + "\n"; }
    } notes;
    const Trajectories t = IngestDataset(d_.dir(), {}, notes);
    EXPECT_CONTAINS(notes.said, stamps == "zero" ? "message 1 has no header stamp"
                                                 : "header stamps do not increase at message 7");
    EXPECT_CONTAINS(notes.said, "the session uses the bag's receive times");
    // The receive times: the CSV's plus a jitter of 0, 0.1 or 0.2 ms.
    for (int i = 0; i < 30; ++i) {
      EXPECT_NEAR(t.sessions[0].time_s[i], 0.01 * i + 0.0001 * (i % 3), 2e-9);
    }
  }
}

TEST_F(Bags, BadBagsAreRefusedNamingTheFile) {
  const std::string csv = SourceCsv(20);
  const std::vector<std::pair<std::string, std::string>> bags = {
      {"drop=b", ":/joint_states:1: lacks joint 'b', which the dataset's channels name"},
      {"type=float64", ":/joint_states: carries std_msgs/Float64 messages, expected "
                       "sensor_msgs/JointState"},
      {"topic=/elsewhere", ": has no topic /joint_states (the manifest's `topic:`); it holds "
                           "/elsewhere (sensor_msgs/JointState, 20 messages)"},
      {"unindexed=1", ": is not indexed"},
      {"truncate=0.02", ": not a readable ROS bag"},
      {"truncate=0.5", ": not a readable ROS bag"},
      {"truncate=0.97", ": not a readable ROS bag"},
      {"compression=bz2 truncate=0.9", ": not a readable ROS bag"},
      // Counts ROS's deserialiser would allocate before finding the message
      // too short (8 GB of positions). The message is 74 bytes: seq and
      // stamp 12, frame_id 4, names 4 + 2 x 5, positions 4 + 16, velocities
      // 4 + 16, efforts 4; the name count ends at byte 20, the position
      // count at byte 34.
      {"corrupt=position", ":/joint_states:3: position[] states 1073741824 elements, more than "
                           "the 40 bytes left in the message hold"},
      {"corrupt=name", ":/joint_states:3: name[] states 1073741824 elements, more than the 54 "
                       "bytes left in the message hold"},
      {"corrupt=trailing", ":/joint_states:3: the message holds 4 bytes after its last field"},
  };
  for (std::size_t i = 0; i < bags.size(); ++i) {
    Bag(csv, "bad" + std::to_string(i) + ".bag", bags[i].first, true);
  }
  Flush();
  for (std::size_t i = 0; i < bags.size(); ++i) {
    SCOPED_TRACE(bags[i].first);
    const std::string name = "bad" + std::to_string(i) + ".bag";
    d_.Manifest("  - {file: " + name + ", demonstrator: alice}\n");
    EXPECT_CONTAINS(IngestError(d_), d_.Path(name) + bags[i].second);
  }
  d_.Write("empty.bag", "");
  d_.Manifest("  - {file: empty.bag, demonstrator: alice}\n");
  EXPECT_CONTAINS(IngestError(d_), d_.Path("empty.bag") + ": not a ROS bag");
}

TEST_F(Bags, ABagWithNoMessagesIsRefused) {
  // A bag python3-rosbag closes without writing any message.
  d_.Write("empty.py", "import rosbag, sys\nrosbag.Bag(sys.argv[1], 'w').close()\n");
  ASSERT_EQ(testing::RunPython(d_.Path("empty.py"), "'" + d_.Path("s.bag") + "'"), 0);
  d_.Manifest("  - {file: s.bag, demonstrator: alice}\n");
  EXPECT_CONTAINS(IngestError(d_), d_.Path("s.bag") + ": the bag holds no messages");
}

}  // namespace
}  // namespace demoplan
