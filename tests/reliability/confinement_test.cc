// A dataset must not reach outside itself: hostile manifests, session files
// and HDF5 files end as exit 2 naming the file, never as its contents in an
// artifact or a message, and never as a hang.
#include <sys/stat.h>

#include "testing/hostile_fixture.h"

namespace demoplan::testing {
namespace {

class Confinement : public ScratchTest {
 protected:
  Outcome Ingest(const std::string& extra = "") {
    return Demoplan("run --quiet --until ingest --dataset " + Quote(root_ / "d") + " --workdir " +
                        Quote(root_ / "w") + " " + extra,
                    60);
  }
  void ExpectRefused(const Outcome& o, const std::string& words) {
    EXPECT_EQ(o.exit_code, 2) << o.output;
    EXPECT_NE(o.output.find(words), std::string::npos) << o.output;
    EXPECT_EQ(o.output.find("root:"), std::string::npos) << "a message quotes /etc/passwd";
    EXPECT_TRUE(Temporaries(root_ / "w").empty());
  }
  // Runs a Python snippet with h5py; `path` is bound to the file to write.
  void H5py(const fs::path& path, const std::string& body) {
    const fs::path script = root_ / "make.py";
    WriteText(script, "import h5py, numpy as np\npath = '" + path.string() + "'\n" + body);
    const Outcome o = Shell(std::string(DEMOPLAN_PYTHON3) + " " + Quote(script));
    ASSERT_EQ(o.exit_code, 0) << o.output;
  }
};

TEST_F(Confinement, RelativePathOutOfTheFolderIsRefused) {
  WriteDataset(root_ / "d", {"s0.csv", "../../../../../../etc/passwd"});
  ExpectRefused(Ingest(), "outside the dataset folder");
}

TEST_F(Confinement, AbsolutePathOutOfTheFolderIsRefused) {
  WriteDataset(root_ / "d", {"s0.csv", "/etc/passwd"});
  ExpectRefused(Ingest(), "outside the dataset folder");
}

TEST_F(Confinement, SymbolicLinkOutOfTheFolderIsRefused) {
  fs::create_directories(root_ / "d");
  fs::create_symlink("/etc/passwd", root_ / "d" / "s1.csv");
  WriteDataset(root_ / "d", {"s0.csv", "s1.csv"});
  const Outcome o = Ingest();
  ExpectRefused(o, "outside the dataset folder");
  EXPECT_NE(o.output.find("resolves to /etc/passwd"), std::string::npos) << o.output;
}

TEST_F(Confinement, AbsolutePathInsideTheFolderIsRead) {
  WriteDataset(root_ / "d", {"s0.csv", "s1.csv"});
  WriteDataset(root_ / "d", {"s0.csv", (root_ / "d" / "s1.csv").string()});
  const Outcome o = Ingest();
  EXPECT_EQ(o.exit_code, 0) << o.output;
}

TEST_F(Confinement, FifoSessionIsRefusedWithoutBlocking) {
  fs::create_directories(root_ / "d");
  ASSERT_EQ(::mkfifo((root_ / "d" / "s1.csv").c_str(), 0644), 0);
  WriteDataset(root_ / "d", {"s0.csv", "s1.csv"});
  ExpectRefused(Ingest(), "FIFO");
}

TEST_F(Confinement, FifoManifestIsRefusedWithoutBlocking) {
  fs::create_directories(root_ / "d");
  ASSERT_EQ(::mkfifo((root_ / "d" / "dataset.yaml").c_str(), 0644), 0);
  ExpectRefused(Ingest(), "FIFO");
}

TEST_F(Confinement, DeviceSessionIsRefusedBeforeReading) {
  fs::create_directories(root_ / "d");
  fs::create_symlink("/dev/zero", root_ / "d" / "s1.csv");
  WriteDataset(root_ / "d", {"s0.csv", "s1.csv"});
  ExpectRefused(Ingest(), "character device");
}

TEST_F(Confinement, FolderSessionIsRefused) {
  fs::create_directories(root_ / "d" / "s1.csv");
  WriteDataset(root_ / "d", {"s0.csv", "s1.csv"});
  ExpectRefused(Ingest(), "a folder");
}

TEST_F(Confinement, SessionLargerThanTheLimitIsRefusedBeforeReading) {
  WriteDataset(root_ / "d", {"s0.csv", "big.csv"});
  // A sparse 2 GB file: reading it would take 2 GB and more.
  Shell("truncate -s 2G " + Quote(root_ / "d" / "big.csv"));
  const Outcome o = Ingest();
  ExpectRefused(o, "ingest.max_file_mb = 1024");
}

TEST_F(Confinement, MessagesQuoteAShortPrintableExcerpt) {
  WriteDataset(root_ / "d", {"s0.csv", "s1.csv"});
  std::string row(200000, 'x');
  row.replace(10, 2, "\xc3\xa9");
  WriteText(root_ / "d" / "s1.csv", "time,j1,j2\n0," + row + ",1\n");
  const Outcome o = Ingest();
  EXPECT_EQ(o.exit_code, 2) << o.output.substr(0, 400);
  EXPECT_LT(o.output.size(), 1000u) << o.output.substr(0, 400);
  EXPECT_NE(o.output.find("\\xc3\\xa9"), std::string::npos) << o.output;
}

TEST_F(Confinement, RobotModelOutsideTheAllowedFoldersIsRefused) {
  const fs::path elsewhere = root_ / "elsewhere" / "arm" / "arm.urdf";
  WriteText(elsewhere,
            "<robot name=\"arm\"><link name=\"base\"/><link name=\"l1\"/>"
            "<joint name=\"j1\" type=\"revolute\"><parent link=\"base\"/><child link=\"l1\"/>"
            "<axis xyz=\"0 0 1\"/><limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/>"
            "</joint><link name=\"l2\"/><joint name=\"j2\" type=\"revolute\"><parent link=\"l1\"/>"
            "<child link=\"l2\"/><axis xyz=\"0 1 0\"/>"
            "<limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/></joint></robot>");
  // The dataset's parent (p/) does not hold elsewhere/.
  WriteDataset(root_ / "p" / "d", {"s0.csv", "s1.csv"},
               "robot_urdf: " + elsewhere.string() + "\n");
  const auto run = [&](const std::string& extra) {
    return Demoplan("run --quiet --until ingest --dataset " + Quote(root_ / "p" / "d") +
                        " --workdir " + Quote(root_ / "w") + " " + extra,
                    60);
  };
  const Outcome refused = run("");
  EXPECT_EQ(refused.exit_code, 2) << refused.output;
  EXPECT_NE(refused.output.find(elsewhere.string()), std::string::npos) << refused.output;
  EXPECT_NE(refused.output.find("--allow-read"), std::string::npos) << refused.output;
  const Outcome allowed = run("--allow-read " + Quote(root_ / "elsewhere"));
  EXPECT_EQ(allowed.exit_code, 0) << allowed.output;
}

TEST_F(Confinement, Hdf5ExternalStorageIsRefused) {
  WriteDataset(root_ / "d", {"s0.csv", "s1.h5"});
  H5py(root_ / "d" / "s1.h5",
       "with h5py.File(path, 'w') as f:\n"
       "    f.create_dataset('data/demo_0/obs/joint_pos', shape=(77, 2), dtype='<f8',\n"
       "                     external=[('/etc/passwd', 0, 77 * 2 * 8)])\n");
  ExpectRefused(Ingest(), "keeps its data in external files");
}

TEST_F(Confinement, Hdf5ExternalLinkIsRefused) {
  WriteDataset(root_ / "d", {"s0.csv", "s1.h5"});
  H5py(root_ / "outside.h5",
       "with h5py.File(path, 'w') as f:\n"
       "    f['joint_pos'] = np.zeros((40, 2))\n");
  H5py(root_ / "d" / "s1.h5",
       "with h5py.File(path, 'w') as f:\n"
       "    g = f.create_group('data/demo_0/obs')\n"
       "    g['joint_pos'] = h5py.ExternalLink('" + (root_ / "outside.h5").string() + "', 'joint_pos')\n");
  ExpectRefused(Ingest(), "external link");
}

TEST_F(Confinement, Hdf5VirtualDatasetIsRefused) {
  WriteDataset(root_ / "d", {"s0.csv", "s1.h5"});
  H5py(root_ / "outside.h5",
       "with h5py.File(path, 'w') as f:\n"
       "    f['x'] = np.zeros((40, 2))\n");
  H5py(root_ / "d" / "s1.h5",
       "layout = h5py.VirtualLayout(shape=(40, 2), dtype='f8')\n"
       "layout[:] = h5py.VirtualSource('" + (root_ / "outside.h5").string() + "', 'x', shape=(40, 2))\n"
       "with h5py.File(path, 'w') as f:\n"
       "    f.create_virtual_dataset('data/demo_0/obs/joint_pos', layout)\n");
  ExpectRefused(Ingest(), "virtual dataset");
}

TEST_F(Confinement, Hdf5DeclaringAGigasampleIsRefusedBeforeAllocating) {
  WriteDataset(root_ / "d", {"s0.csv", "s1.h5"});
  H5py(root_ / "d" / "s1.h5",
       "with h5py.File(path, 'w') as f:\n"
       "    f.create_dataset('data/demo_0/obs/joint_pos', shape=(10**9, 2), dtype='<f8',\n"
       "                     chunks=(1024, 2))\n");
  ASSERT_LT(fs::file_size(root_ / "d" / "s1.h5"), 100000u);
  ExpectRefused(Ingest(), "more than ingest.max_samples = 5,000,000");
}

}  // namespace
}  // namespace demoplan::testing
