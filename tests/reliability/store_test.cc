// The cache must be sound and every fault a clear exit: swapped, edited and
// misplaced artifacts are never trusted, a deleted lock does not let a
// second run in, bad environments are exit 2, and writes go only where
// asked, as asked.
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>

#include <chrono>
#include <thread>

#include <nlohmann/json.hpp>

#include "pipeline/lock.h"
#include "testing/hostile_fixture.h"

namespace demoplan::testing {
namespace {

class Store : public ScratchTest {
 protected:
  void SetUp() override {
    ScratchTest::SetUp();
    WriteDataset(root_ / "d", {"s0.csv", "s1.csv", "s2.csv"});
  }
  Outcome Run(const std::string& until = "denoise", const std::string& extra = "") {
    return Demoplan("run --quiet --until " + until + " --dataset " + Quote(root_ / "d") +
                        " --workdir " + Quote(root_ / "w") + " " + extra,
                    120);
  }
  Outcome Verify() { return Demoplan("verify --workdir " + Quote(root_ / "w"), 60); }
  // The stored artifact of `stage` in the newest run record.
  fs::path ArtifactOf(const std::string& stage) {
    const auto record = Record();
    for (const auto& s : record.at("stages")) {
      if (s.at("name") == stage) {
        return root_ / "w" / "store" / s.at("type").get<std::string>() /
               (s.at("key").get<std::string>() + ".h5");
      }
    }
    ADD_FAILURE() << "no stage " << stage;
    return {};
  }
  nlohmann::json Record() {
    std::vector<fs::path> records;
    for (const auto& e : fs::directory_iterator(root_ / "w" / "runs")) records.push_back(e.path());
    std::sort(records.begin(), records.end());
    return nlohmann::json::parse(ReadText(records.back()));
  }
  nlohmann::json StageRecord(const nlohmann::json& record, const std::string& stage) {
    for (const auto& s : record.at("stages")) {
      if (s.at("name") == stage) return s;
    }
    return {};
  }
};

TEST_F(Store, SwappedArtifactIsRefusedByVerifyAndRecomputedByRun) {
  ASSERT_EQ(Run().exit_code, 0);
  const fs::path ingest = ArtifactOf("ingest"), denoise = ArtifactOf("denoise");
  const std::string clean_hash = StageRecord(Record(), "denoise").at("content_hash");
  fs::copy_file(ingest, denoise, fs::copy_options::overwrite_existing);
  fs::copy_file(ingest.string() + ".sha256", denoise.string() + ".sha256",
                fs::copy_options::overwrite_existing);
  const Outcome verify = Verify();
  EXPECT_EQ(verify.exit_code, 2) << verify.output;
  EXPECT_NE(verify.output.find(denoise.string()), std::string::npos) << verify.output;
  EXPECT_NE(verify.output.find("not its file name's"), std::string::npos) << verify.output;
  const Outcome run = Run();
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("recomputing"), std::string::npos) << run.output;
  const nlohmann::json after = StageRecord(Record(), "denoise");
  EXPECT_TRUE(after.at("computed").get<bool>());
  EXPECT_EQ(after.at("content_hash"), clean_hash);
  EXPECT_EQ(Verify().exit_code, 0);
}

TEST_F(Store, ArtifactEditedWithItsDigestRegeneratedIsRecomputed) {
  ASSERT_EQ(Run().exit_code, 0);
  const fs::path denoise = ArtifactOf("denoise");
  const std::string clean_hash = StageRecord(Record(), "denoise").at("content_hash");
  const fs::path script = root_ / "edit.py";
  WriteText(script,
            "import h5py, hashlib, sys\n"
            "path = sys.argv[1]\n"
            "with h5py.File(path, 'r+') as f:\n"
            "    f['q'][0, 0] = f['q'][0, 0] + 1.0\n"
            "open(path + '.sha256', 'w').write(hashlib.sha256(open(path, 'rb').read()).hexdigest() + '\\n')\n");
  ASSERT_EQ(Shell(std::string(DEMOPLAN_PYTHON3) + " " + Quote(script) + " " + Quote(denoise)).exit_code, 0);
  const Outcome verify = Verify();
  EXPECT_EQ(verify.exit_code, 2) << verify.output;
  EXPECT_NE(verify.output.find("content hash mismatch"), std::string::npos) << verify.output;
  const Outcome run = Run();
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("content hash mismatch"), std::string::npos) << run.output;
  EXPECT_TRUE(StageRecord(Record(), "denoise").at("computed").get<bool>());
  EXPECT_EQ(StageRecord(Record(), "denoise").at("content_hash"), clean_hash);
  EXPECT_EQ(Verify().exit_code, 0);
}

TEST_F(Store, ArtifactOrDigestThatIsAFolderIsNotIntact) {
  ASSERT_EQ(Run().exit_code, 0);
  const fs::path denoise = ArtifactOf("denoise");
  fs::remove(denoise.string() + ".sha256");
  fs::create_directories(denoise.string() + ".sha256");
  const fs::path ingest = ArtifactOf("ingest");
  fs::remove(ingest);
  fs::create_directories(ingest);
  const Outcome verify = Verify();
  EXPECT_EQ(verify.exit_code, 2) << verify.output;
  EXPECT_EQ(verify.output.find("all intact"), std::string::npos) << verify.output;
  EXPECT_NE(verify.output.find("2 corrupt"), std::string::npos) << verify.output;
}

TEST_F(Store, DeletedLockDoesNotLetASecondRunIn) {
  const std::string workdir = (root_ / "w").string();
  WorkdirLock held(workdir, 0, [](const std::string&) {});
  fs::remove(root_ / "w" / "lock");
  const Outcome second = Run("ingest");
  EXPECT_EQ(second.exit_code, 2) << second.output;
  EXPECT_NE(second.output.find("in use by another demoplan run"), std::string::npos)
      << second.output;
}

TEST_F(Store, MalformedRunRecordIsExitTwoNamingIt) {
  ASSERT_EQ(Run("ingest").exit_code, 0);
  const fs::path bad = root_ / "w" / "runs" / "99999999T999999999Z-1.json";
  for (const std::string& text : {std::string("{\"status\": 3}"), std::string("[1, 2"),
                                  std::string("{\"status\": \"ok\", \"stages\": [{\"name\": \"regions\", \"type\": \"../../../etc\", \"key\": \"x\"}]}")}) {
    WriteText(bad, text);
    for (const std::string& command : {"run --quiet --until ingest --dataset " + Quote(root_ / "d"),
                                       std::string("status"), std::string("assess"),
                                       std::string("plan --from 0,0")}) {
      const Outcome o = Demoplan(command + " --workdir " + Quote(root_ / "w"), 60);
      EXPECT_EQ(o.exit_code, 2) << command << ": " << o.output;
      EXPECT_NE(o.output.find(bad.string()), std::string::npos) << command << ": " << o.output;
    }
  }
}

TEST_F(Store, WorkdirThatIsAFileIsExitTwo) {
  WriteText(root_ / "w", "not a folder");
  for (const std::string& command : {std::string("run --quiet --until ingest --dataset ") + Quote(root_ / "d"),
                                     std::string("verify")}) {
    const Outcome o = Demoplan(command + " --workdir " + Quote(root_ / "w"), 60);
    EXPECT_EQ(o.exit_code, 2) << command << ": " << o.output;
    EXPECT_NE(o.output.find("not a folder"), std::string::npos) << o.output;
  }
}

TEST_F(Store, ParamsFileProblemsAreExitTwoNamingThePlace) {
  const auto run_with = [&](const fs::path& params) {
    return Demoplan("run --quiet --until ingest --dataset " + Quote(root_ / "d") + " --workdir " +
                        Quote(root_ / "w") + " --params " + Quote(params),
                    60);
  };
  WriteText(root_ / "dup.yaml", "denoise:\n  resample_hz: 10\ndenoise.resample_hz: 20\n");
  Outcome o = run_with(root_ / "dup.yaml");
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_NE(o.output.find("dup.yaml:3:"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("set twice"), std::string::npos) << o.output;

  WriteText(root_ / "dupkey.yaml", "denoise:\n  resample_hz: 10\n  resample_hz: 20\n");
  o = run_with(root_ / "dupkey.yaml");
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_NE(o.output.find("appears twice"), std::string::npos) << o.output;

  WriteText(root_ / "key.yaml", "? [denoise, resample_hz]\n: 10\n");
  o = run_with(root_ / "key.yaml");
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_NE(o.output.find("plain name"), std::string::npos) << o.output;

  fs::create_directories(root_ / "folder.yaml");
  o = run_with(root_ / "folder.yaml");
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_NE(o.output.find("a folder"), std::string::npos) << o.output;

  ASSERT_EQ(::mkfifo((root_ / "fifo.yaml").c_str(), 0644), 0);
  o = run_with(root_ / "fifo.yaml");
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_NE(o.output.find("FIFO"), std::string::npos) << o.output;

  // A huge value is quoted, not echoed.
  WriteText(root_ / "huge.yaml", "denoise.smoother: " + std::string(8 << 20, 'w') + "\n");
  o = run_with(root_ / "huge.yaml");
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_LT(o.output.size(), 2000u);
  o = Demoplan("run --quiet --until ingest --workdir " + Quote(root_ / "w") +
                   " --set denoise.resample_hz=" + std::string(100000, '9') + "x",
               60);
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_LT(o.output.size(), 2000u);
}

TEST_F(Store, StageOutThatIsAFolderOrDeviceIsExitTwo) {
  ASSERT_EQ(Run("ingest").exit_code, 0);
  const fs::path ingest = ArtifactOf("ingest");
  fs::create_directories(root_ / "out.h5");
  Outcome o = Demoplan("stage denoise --in " + Quote(ingest) + " --out " + Quote(root_ / "out.h5"), 60);
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_NE(o.output.find("a folder"), std::string::npos) << o.output;
  ASSERT_EQ(::mkfifo((root_ / "fifo.h5").c_str(), 0644), 0);
  o = Demoplan("stage denoise --in " + Quote(ingest) + " --out " + Quote(root_ / "fifo.h5"), 60);
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_NE(o.output.find("FIFO"), std::string::npos) << o.output;
  struct stat st {};
  ASSERT_EQ(::stat((root_ / "fifo.h5").c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode)) << "the FIFO was replaced";
  // A symbolic link is not written through, and its target is untouched.
  WriteText(root_ / "target.h5", "keep");
  fs::create_symlink(root_ / "target.h5", root_ / "link.h5");
  o = Demoplan("stage denoise --in " + Quote(ingest) + " --out " + Quote(root_ / "link.h5"), 60);
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_NE(o.output.find("symbolic link"), std::string::npos) << o.output;
  EXPECT_EQ(ReadText(root_ / "target.h5"), "keep");
  EXPECT_TRUE(fs::is_symlink(root_ / "link.h5"));
  // A character device node (as root only).
  if (::mknod((root_ / "fakenull").c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0) {
    o = Demoplan("stage denoise --in " + Quote(ingest) + " --out " + Quote(root_ / "fakenull"), 60);
    EXPECT_EQ(o.exit_code, 2) << o.output;
    ASSERT_EQ(::stat((root_ / "fakenull").c_str(), &st), 0);
    EXPECT_TRUE(S_ISCHR(st.st_mode)) << "the device node was replaced";
  }
  EXPECT_TRUE(Temporaries(root_).empty());
  // A regular file is replaced, atomically.
  o = Demoplan("stage denoise --in " + Quote(ingest) + " --out " + Quote(root_ / "target.h5"), 60);
  EXPECT_EQ(o.exit_code, 0) << o.output;
  EXPECT_EQ(Demoplan("inspect " + Quote(root_ / "target.h5")).exit_code, 0);
}

TEST_F(Store, StaleTemporariesAreRemovedByTheNextRun) {
  ASSERT_EQ(Run("ingest").exit_code, 0);
  const fs::path ingest = ArtifactOf("ingest");
  WriteText(ingest.parent_path() / ("." + ingest.filename().string() + ".tmp-12345"), "half");
  fs::create_directories(root_ / "w" / ".report-tmp-12345" / "x");
  WriteText(root_ / "w" / "runs" / ".r.json.tmp-999-0a1b2c3d", "{");
  ASSERT_EQ(Temporaries(root_ / "w").size(), 3u);
  const Outcome o = Run("ingest");
  EXPECT_EQ(o.exit_code, 0) << o.output;
  EXPECT_NE(o.output.find("removed 3 temporary files"), std::string::npos) << o.output;
  EXPECT_TRUE(Temporaries(root_ / "w").empty());
}

TEST_F(Store, ARunStartedWithItsStandardDescriptorsClosedLeavesAWholeStore) {
  // Left closed, descriptors 1 and 2 would be the first files the run opens
  // (the lock, then each artifact in turn), and the table and the messages
  // (-v: one per stage) would go into them. Which message meets which file
  // depends on timing, so this checks the outcome; common/FileIo's test
  // checks the descriptors themselves.
  const Outcome closed = Shell("cd " + std::string(DEMOPLAN_SOURCE_DIR) + " && (exec 0<&- 1>&- 2>&-; " +
                                   DEMOPLAN_BINARY + " run -v --until embed.isomap --dataset " +
                                   Quote(root_ / "d") + " --workdir " + Quote(root_ / "w") +
                                   "); echo \"exit $?\"",
                               120);
  ASSERT_NE(closed.output.find("exit 0"), std::string::npos) << closed.output;
  const Outcome verify = Verify();
  EXPECT_EQ(verify.exit_code, 0) << verify.output;
  const Outcome again = Run("embed.isomap");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  const nlohmann::json record = Record();
  EXPECT_GE(record.at("stages").size(), 4u);
  for (const auto& stage : record.at("stages")) {
    EXPECT_FALSE(stage.at("computed").get<bool>()) << stage.at("name") << " was not reused";
  }
  // The reason each stage ran is a message, never part of an artifact.
  for (const auto& entry : fs::recursive_directory_iterator(root_ / "w" / "store")) {
    if (!entry.is_regular_file()) continue;
    EXPECT_EQ(ReadText(entry.path()).find("not run before in this workdir"), std::string::npos)
        << entry.path() << " holds the run's messages";
  }
}

TEST_F(Store, InterruptIsExit130AndLeavesTheStoreConsistent) {
  // A dataset big enough that denoise runs for a while.
  std::vector<std::string> files;
  for (int i = 0; i < 40; ++i) files.push_back("s" + std::to_string(i) + ".csv");
  WriteDataset(root_ / "d", files);
  for (const auto& f : files) WriteText(root_ / "d" / f, SessionCsv(30000, files.size() * 0.01));
  const Outcome o = Shell("cd " + std::string(DEMOPLAN_SOURCE_DIR) + " && (" + DEMOPLAN_BINARY +
                              " run --until neighbours --dataset " + Quote(root_ / "d") +
                              " --workdir " + Quote(root_ / "w") +
                              " & pid=$!; sleep 2; kill -INT $pid; wait $pid)",
                          120);
  EXPECT_EQ(o.exit_code, 130) << o.output;
  EXPECT_NE(o.output.find("interrupted"), std::string::npos) << o.output;
  EXPECT_TRUE(Temporaries(root_ / "w").empty());
  EXPECT_EQ(Verify().exit_code, 0);
}

}  // namespace
}  // namespace demoplan::testing
