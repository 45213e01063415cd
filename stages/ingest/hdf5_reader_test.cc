// robomimic-layout HDF5 files as robomimic's own tools write them (h5py):
// the default observation key, and operator masks as demonstrators with
// their skill levels.

#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "stages/ingest/ingest.h"
#include "stages/ingest/ingest_test_support.h"

namespace demoplan {
namespace {

using testing::Dataset;
using testing::IngestError;

// Writes a robomimic multi-human file: 20 demos of 7 joints under
// data/demo_<i>/obs/robot0_joint_pos (with the other observations robomimic
// stores), mask/<level>_operator_<k> as numpy byte strings, and the
// train/valid and per-level masks robomimic also has. Arguments: path, then
// key=value options: key=NAME (the joint observation's name),
// twice=1 (demo_3 listed by two operators), ghost=1 (a mask lists demo_99),
// vlen=1 (masks as variable-length str, as h5py writes Python str).
const char* kWriteRobomimic = R"(
import sys
import h5py, numpy as np
path = sys.argv[1]
opt = dict(a.split('=', 1) for a in sys.argv[2:])
rng = np.random.default_rng(3)
operators = {'worse_operator_1': [0, 1, 2], 'worse_operator_2': [3, 4, 5],
             'okay_operator_1': [6, 7, 8], 'okay_operator_2': [9, 10, 11],
             'better_operator_1': [12, 13, 14, 15], 'better_operator_2': [16, 17, 18, 19]}
if opt.get('twice') == '1':
    operators['okay_operator_1'].append(3)
if opt.get('ghost') == '1':
    operators['better_operator_2'].append(99)
with h5py.File(path, 'w') as f:
    data = f.create_group('data')
    data.attrs['total'] = 0
    for i in range(20):
        n = 15 + i
        g = data.create_group('demo_%d' % i)
        g.attrs['num_samples'] = n
        q = np.cumsum(rng.normal(0, 0.01, (n, 7)), axis=0) + 0.1 * i
        g.create_dataset('obs/' + opt.get('key', 'robot0_joint_pos'), data=q)
        g.create_dataset('obs/robot0_eef_pos', data=rng.normal(0, 1, (n, 3)))
        g.create_dataset('obs/robot0_gripper_qpos', data=rng.normal(0, 1, (n, 2)))
        g.create_dataset('actions', data=rng.normal(0, 1, (n, 7)))
    def names(demos):
        if opt.get('vlen') == '1':
            return np.array(['demo_%d' % d for d in demos], dtype=h5py.string_dtype())
        return np.array([('demo_%d' % d).encode() for d in demos], dtype='S')
    for name, demos in operators.items():
        f.create_dataset('mask/' + name, data=names(demos))
    f.create_dataset('mask/train', data=names(range(18)))
    f.create_dataset('mask/valid', data=names([18, 19]))
    f.create_dataset('mask/better', data=names(range(12, 20)))
)";

// The same q as the script writes, read back by h5py into a CSV: an
// independent reading of demo `demo`.
const char* kDumpDemo = R"(
import sys
import h5py, numpy as np
with h5py.File(sys.argv[1], 'r') as f:
    q = f['data/demo_%s/obs/robot0_joint_pos' % sys.argv[2]][()]
np.savetxt(sys.argv[3], q, fmt='%.17g', delimiter=',')
)";

class Robomimic : public ::testing::Test {
 protected:
  void Write(const std::string& options = "") {
    const std::string script = d_.Write("write.py", kWriteRobomimic);
    ASSERT_EQ(testing::RunPython(script, "'" + d_.Path("can_mh.hdf5") + "' " + options), 0);
  }
  void Manifest(const std::string& extra = "") {
    std::string channels;
    for (int k = 1; k <= 7; ++k) channels += "  - {name: q" + std::to_string(k) + ", unit: rad}\n";
    d_.Write("dataset.yaml", "name: can-mh\n" + extra + "channels:\n" + channels +
                                 "sessions:\n  - {file: can_mh.hdf5}\n");
  }
  Dataset d_;
};

TEST_F(Robomimic, OperatorMasksAreDemonstratorsWithOrderedLevels) {
  Write();
  Manifest();
  struct Notes : Reporter {
    std::string said;
    void Info(std::string_view m) override { said += std::string(m) + "\n"; }
  } notes;
  const Trajectories t = IngestDataset(d_.dir(), {}, notes);
  ASSERT_EQ(t.sessions.size(), 20u);
  EXPECT_EQ(t.processing["demonstrators"], 6);
  EXPECT_EQ(t.skill_levels, (std::vector<std::string>{"worse", "okay", "better"}));
  const std::map<int, std::pair<std::string, std::string>> expected = {
      {0, {"worse_operator_1", "worse"}},    {5, {"worse_operator_2", "worse"}},
      {6, {"okay_operator_1", "okay"}},      {11, {"okay_operator_2", "okay"}},
      {12, {"better_operator_1", "better"}}, {19, {"better_operator_2", "better"}}};
  for (const auto& [demo, who] : expected) {
    const Session& s = t.sessions[demo];
    EXPECT_EQ(s.id, "can_mh/demo_" + std::to_string(demo));
    EXPECT_EQ(s.demonstrator, who.first) << s.id;
    EXPECT_EQ(s.skill, who.second) << s.id;
    EXPECT_EQ(s.q.rows(), 15 + demo);
  }
  // The key chosen is reported.
  EXPECT_CONTAINS(notes.said, "can_mh.hdf5: channels from data/demo_0/obs/robot0_joint_pos and "
                              "its like (ingest.hdf5_key = auto)");
  // The values are those h5py reads.
  const std::string dump = d_.Write("dump.py", kDumpDemo);
  for (int demo : {0, 13, 19}) {
    ASSERT_EQ(testing::RunPython(dump, "'" + d_.Path("can_mh.hdf5") + "' " + std::to_string(demo) +
                                           " '" + d_.Path("q.csv") + "'"),
              0);
    std::ifstream in(d_.Path("q.csv"));
    std::string line;
    for (long r = 0; std::getline(in, line); ++r) {
      std::stringstream fields(line);
      std::string f;
      for (int k = 0; std::getline(fields, f, ','); ++k) {
        EXPECT_EQ(t.sessions[demo].q(r, k), std::stod(f)) << "demo " << demo << " row " << r;
      }
    }
  }
}

TEST_F(Robomimic, TheFileAloneIsADatasetWithAnInferredManifest) {
  Write();
  const Trajectories t = IngestDataset(d_.Path("can_mh.hdf5"), {}, SilentReporter());
  ASSERT_EQ(t.sessions.size(), 20u);
  EXPECT_EQ(t.channel_names, (std::vector<std::string>{"q1", "q2", "q3", "q4", "q5", "q6", "q7"}));
  EXPECT_EQ(t.processing["demonstrators"], 6);
  EXPECT_EQ(t.skill_levels, (std::vector<std::string>{"worse", "okay", "better"}));
  EXPECT_EQ(t.sessions[13].demonstrator, "better_operator_1");
  EXPECT_EQ(t.sessions[13].skill, "better");
  EXPECT_EQ(t.sessions[13].id, "can_mh/demo_13");
}

TEST_F(Robomimic, VariableLengthMaskNamesAndOtherKeys) {
  Write("vlen=1 key=joint_positions");
  Manifest();
  const Trajectories t = IngestDataset(d_.dir(), {}, SilentReporter());
  EXPECT_EQ(t.sessions[7].demonstrator, "okay_operator_1");
  // A manifest's demonstrator and skill win over the masks'; its
  // skill_levels must hold the masks' levels.
  d_.Write("dataset.yaml", "name: can-mh\nskill_levels: [novice, expert]\nchannels: [a,b,c,d,e,f,g]\n"
                           "sessions:\n  - {file: can_mh.hdf5}\n");
  EXPECT_CONTAINS(IngestError(d_), d_.Path("can_mh.hdf5") + ":mask/worse_operator_1: operator level "
                                   "'worse' is not one of skill_levels");
  d_.Write("dataset.yaml", "name: can-mh\nchannels: [a,b,c,d,e,f,g]\n"
                           "sessions:\n  - {file: can_mh.hdf5, demonstrator: lab, skill: pro}\n");
  const Trajectories named = IngestDataset(d_.dir(), {}, SilentReporter());
  EXPECT_EQ(named.sessions[19].demonstrator, "lab");
  EXPECT_EQ(named.sessions[19].skill, "pro");
}

TEST_F(Robomimic, InconsistentMasksAreRefused) {
  Write("twice=1");
  Manifest();
  EXPECT_CONTAINS(IngestError(d_), d_.Path("can_mh.hdf5") + ":mask/worse_operator_2: lists demo_3, "
                                   "which mask/okay_operator_1 lists too");
  Write("ghost=1");
  EXPECT_CONTAINS(IngestError(d_), d_.Path("can_mh.hdf5") + ":mask/better_operator_2: lists "
                                   "'demo_99', which is no demo of data/");
}

TEST_F(Robomimic, ADemoNoMaskListsNeedsADemonstrator) {
  Write();
  // Only demo 0 of the file; drop its operator by naming a demo outside the
  // masks: rewrite the masks without demo_0.
  d_.Write("unmask.py", "import h5py, sys, numpy as np\nf = h5py.File(sys.argv[1], 'a')\n"
                        "del f['mask/worse_operator_1']\n"
                        "f.create_dataset('mask/worse_operator_1', data=np.array([b'demo_1']))\n");
  ASSERT_EQ(testing::RunPython(d_.Path("unmask.py"), "'" + d_.Path("can_mh.hdf5") + "'"), 0);
  Manifest();
  EXPECT_CONTAINS(IngestError(d_), "sessions[0].demonstrator is missing (and no "
                                   "mask/<level>_operator_<k> of can_mh.hdf5 lists data/demo_0)");
}

}  // namespace
}  // namespace demoplan
