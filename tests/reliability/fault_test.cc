// Fault injection on whole runs of the pipeline: kill -9 at seeded random
// moments, a write failure at every write call (a disk that fills up), a
// read-only store, and a robot model changed under a finished run. After
// each fault, `verify` is clean, nothing temporary is left, and a later run
// agrees with a clean one.
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <random>
#include <set>

#include <nlohmann/json.hpp>

#include "testing/hostile_fixture.h"

namespace demoplan::testing {
namespace {

// The planar-slot dataset and its robot, copied so that a test may change
// them; `--until` keeps runs short while crossing every kind of stage that
// writes (store artifacts, run records; report with the full run).
class Faults : public ScratchTest {
 protected:
  void SetUp() override {
    ScratchTest::SetUp();
    const fs::path source = fs::path(DEMOPLAN_SOURCE_DIR) / "datasets";
    fs::create_directories(root_ / "datasets" / "robots");
    fs::copy(source / "planar-slot", root_ / "datasets" / "planar-slot",
             fs::copy_options::recursive);
    fs::copy(source / "robots" / "planar2", root_ / "datasets" / "robots" / "planar2",
             fs::copy_options::recursive);
    dataset_ = root_ / "datasets" / "planar-slot";
  }
  std::string RunArgs(const fs::path& workdir, const std::string& until) {
    return "run --quiet --jobs 2 --dataset " + Quote(dataset_) + " --workdir " + Quote(workdir) +
           (until.empty() ? "" : " --until " + until);
  }
  Outcome Run(const fs::path& workdir, const std::string& until = "",
              const std::string& environment = "") {
    return Shell("cd " + std::string(DEMOPLAN_SOURCE_DIR) + " && " + environment + " " +
                     DEMOPLAN_BINARY + " " + RunArgs(workdir, until),
                 300);
  }
  // A clean run into root_/clean under the fault shim in one of its
  // counting modes (`fault`): what it counted, or -1.
  long CountedCleanRun(const std::string& fault) {
    const fs::path count_file = root_ / "count";
    const Outcome o = Run(root_ / "clean", "", Shim() + " DEMOPLAN_FAULT=" + fault +
                                                   " DEMOPLAN_FAULT_COUNT_FILE=" + Quote(count_file));
    EXPECT_EQ(o.exit_code, 0) << o.output;
    const std::string count = ReadText(count_file);
    return count.empty() ? -1 : std::stol(count);
  }
  // `chosen` topped up to `size` values by seeded uniform draws from
  // [low, high] (a new seed draws others).
  static std::set<long> ToppedUp(std::set<long> chosen, long low, long high, long size, unsigned seed) {
    std::mt19937 random(seed);
    std::uniform_int_distribution<long> any(low, high);
    while (static_cast<long>(chosen.size()) < size) chosen.insert(any(random));
    return chosen;
  }
  static std::string Shim() { return std::string("LD_PRELOAD=") + DEMOPLAN_FAULT_SHIM; }
  // stage -> content hash of the newest successful run.
  std::map<std::string, std::string> Hashes(const fs::path& workdir) {
    std::vector<fs::path> records;
    for (const auto& e : fs::directory_iterator(workdir / "runs")) {
      if (e.path().filename().string().front() != '.') records.push_back(e.path());
    }
    std::sort(records.begin(), records.end());
    std::map<std::string, std::string> hashes;
    for (auto it = records.rbegin(); it != records.rend(); ++it) {
      const auto record = nlohmann::json::parse(ReadText(*it));
      if (record.at("status") != "ok") continue;
      for (const auto& s : record.at("stages")) hashes[s.at("name")] = s.at("content_hash");
      break;
    }
    return hashes;
  }
  void ExpectConsistent(const fs::path& workdir, const std::string& context) {
    EXPECT_TRUE(Temporaries(workdir).empty()) << context;
    const Outcome verify = Demoplan("verify --workdir " + Quote(workdir), 120);
    EXPECT_EQ(verify.exit_code, 0) << context << "\n" << verify.output;
  }
  fs::path dataset_;
};

TEST_F(Faults, KillNineAtSeededMomentsThenAgreesWithACleanRun) {
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(Run(root_ / "clean").exit_code, 0);
  const double clean_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto clean = Hashes(root_ / "clean");
  ASSERT_EQ(clean.size(), 14u);  // one artifact per stage of the default graph

  std::mt19937 random(20261214);
  std::uniform_real_distribution<double> moment(0.05, 0.95);
  const fs::path work = root_ / "killed";
  for (int kill = 0; kill < 5; ++kill) {
    const double at_s = moment(random) * clean_s;
    const Outcome o = Shell("cd " + std::string(DEMOPLAN_SOURCE_DIR) + " && (" + DEMOPLAN_BINARY +
                                " " + RunArgs(work, "") + " & pid=$!; sleep " +
                                std::to_string(at_s) + "; kill -9 $pid; wait $pid)",
                            300);
    // Killed (137), or done before the moment came (0).
    EXPECT_TRUE(o.exit_code == 137 || o.exit_code == 0) << o.output;
    const Outcome verify = Demoplan("verify --workdir " + Quote(work), 120);
    EXPECT_EQ(verify.exit_code, 0) << "after kill -9 at " << at_s << " s\n" << verify.output;
  }
  const Outcome finish = Run(work);
  ASSERT_EQ(finish.exit_code, 0) << finish.output;
  EXPECT_EQ(Hashes(work), clean);
  ExpectConsistent(work, "after the kills");
}

TEST_F(Faults, WriteFailureAtEveryWriteCallIsExitTwoAndLeavesNothingTrustedWrongly) {
  const std::string shim = Shim();
  const long writes = CountedCleanRun("count");
  ASSERT_GT(writes, 20);
  const auto clean = Hashes(root_ / "clean");

  // The first four write calls, the last four and a seeded sample between
  // are each tried as the first to fail (a new seed tries other calls).
  std::set<long> ends;
  for (long k = 1; k <= std::min(writes, 4L); ++k) ends.insert(k);
  for (long k = std::max(1L, writes - 3); k <= writes; ++k) ends.insert(k);
  const std::set<long> failing = ToppedUp(ends, 1, writes, std::min(writes, 16L), 14);
  int checked = 0;
  for (const long k : failing) {
    const fs::path work = root_ / ("full_" + std::to_string(k));
    const Outcome o =
        Run(work, "", shim + " DEMOPLAN_FAULT=enospc:" + std::to_string(k));
    EXPECT_EQ(o.exit_code, 2) << "write " << k << " of " << writes << " failed:\n" << o.output;
    EXPECT_NE(o.output.find("No space left on device"), std::string::npos)
        << "write " << k << ":\n" << o.output;
    ExpectConsistent(work, "after write " + std::to_string(k) + " failed");
    // Every fourth: the disk has room again and the run completes as a
    // clean one would.
    if (checked++ % 4 == 0) {
      const Outcome again = Run(work);
      EXPECT_EQ(again.exit_code, 0) << again.output;
      EXPECT_EQ(Hashes(work), clean) << "after write " << k << " failed";
    }
    fs::remove_all(work);
  }
  std::printf("write failures injected at %d of %ld write calls; each exit 2, store consistent\n",
              checked, writes);
}

// Kill -9 at the worst moments, deterministically: right after a rename,
// when one file of an artifact and its digest is in place and the other
// may not be. Each death leaves a store that `verify` trusts, and a later
// run agrees with a clean one.
TEST_F(Faults, DeathRightAfterARenameLeavesAStoreVerifyTrusts) {
  const std::string shim = Shim();
  const long renames = CountedCleanRun("die-after-rename:0");
  ASSERT_GT(renames, 10);
  const auto clean = Hashes(root_ / "clean");
  // The first six renames (the first artifacts and their digests) and a
  // seeded sample of the rest.
  const std::set<long> dying = ToppedUp({1, 2, 3, 4, 5, 6}, 7, renames, std::min(renames, 12L), 25);
  int resumed = 0;
  for (const long k : dying) {
    const fs::path work = root_ / ("died_" + std::to_string(k));
    const Outcome o = Run(work, "", shim + " DEMOPLAN_FAULT=die-after-rename:" + std::to_string(k));
    EXPECT_EQ(o.exit_code, 137) << "rename " << k << " of " << renames << ":\n" << o.output;
    const Outcome verify = Demoplan("verify --workdir " + Quote(work), 120);
    EXPECT_EQ(verify.exit_code, 0) << "after rename " << k << " of " << renames << "\n" << verify.output;
    if (resumed++ % 3 == 0) {
      const Outcome again = Run(work);
      EXPECT_EQ(again.exit_code, 0) << again.output;
      EXPECT_EQ(Hashes(work), clean) << "after rename " << k;
      ExpectConsistent(work, "after rename " + std::to_string(k));
    }
    fs::remove_all(work);
  }
}

// The same deaths where a corrupt artifact already holds the path the run
// rewrites: the new digest may land beside the old bytes, which it must
// not vouch for. A resumed run agrees with a clean one, so nothing made
// from the corrupt file was trusted.
TEST_F(Faults, DeathOverACorruptArtifactTrustsNothingWrongly) {
  const std::string shim = Shim();
  ASSERT_EQ(Run(root_ / "clean").exit_code, 0);
  const auto clean = Hashes(root_ / "clean");
  fs::path denoise;
  for (const auto& entry : fs::directory_iterator(root_ / "clean" / "runs")) {
    const auto record = nlohmann::json::parse(ReadText(entry.path()));
    for (const auto& st : record.at("stages")) {
      if (st.at("name") == "denoise") {
        denoise = fs::path("store") / st.at("type").get<std::string>() / (st.at("key").get<std::string>() + ".h5");
      }
    }
  }
  ASSERT_FALSE(denoise.empty());
  for (int k = 1; k <= 3; ++k) {
    const fs::path work = root_ / ("corrupt_" + std::to_string(k));
    fs::copy(root_ / "clean", work, fs::copy_options::recursive);
    {
      // One byte of the data, near the end of the file, flipped.
      std::fstream file(work / denoise, std::ios::in | std::ios::out | std::ios::binary);
      file.seekg(-64, std::ios::end);
      const char byte = static_cast<char>(file.get() ^ 0x5a);
      file.seekp(-64, std::ios::end);
      file.put(byte);
    }
    const Outcome o = Run(work, "", shim + " DEMOPLAN_FAULT=die-after-rename:" + std::to_string(k));
    EXPECT_TRUE(o.exit_code == 137 || o.exit_code == 0) << o.output;
    const Outcome again = Run(work);
    EXPECT_EQ(again.exit_code, 0) << again.output;
    EXPECT_EQ(Hashes(work), clean) << "after rename " << k;
    ExpectConsistent(work, "after rename " + std::to_string(k) + " over a corrupt artifact");
    fs::remove_all(work);
  }
}

TEST_F(Faults, ReadOnlyStoreIsExitTwoAndStillReadable) {
  ASSERT_EQ(Run(root_ / "w", "regions").exit_code, 0);
  const std::string readonly = Shim() +
                               " DEMOPLAN_FAULT=erofs DEMOPLAN_FAULT_PREFIX=" +
                               Quote(root_ / "w");
  const Outcome run = Run(root_ / "w", "regions", readonly);
  EXPECT_EQ(run.exit_code, 2) << run.output;
  EXPECT_NE(run.output.find("Read-only file system"), std::string::npos) << run.output;
  const Outcome status = Shell("cd " + std::string(DEMOPLAN_SOURCE_DIR) + " && " + readonly + " " +
                                   DEMOPLAN_BINARY + " status --dataset " + Quote(dataset_) +
                                   " --workdir " + Quote(root_ / "w"),
                               120);
  EXPECT_EQ(status.exit_code, 0) << status.output;
  const Outcome verify = Shell("cd " + std::string(DEMOPLAN_SOURCE_DIR) + " && " + readonly + " " +
                                   DEMOPLAN_BINARY + " verify --workdir " + Quote(root_ / "w"),
                               120);
  EXPECT_EQ(verify.exit_code, 0) << verify.output;
  ExpectConsistent(root_ / "w", "after the read-only run");
}

TEST_F(Faults, ChangedRobotModelReRunsWhatReadsItAndAgreesWithAFreshRun) {
  ASSERT_EQ(Run(root_ / "w", "safeset", "").exit_code, 0);
  const fs::path urdf = root_ / "datasets" / "robots" / "planar2" / "planar2.urdf";
  std::string xml = ReadText(urdf);
  // Widen the forearm's collision capsule.
  const std::string from = "<capsule radius=\"0.02\" length=\"0.4\"/>";
  ASSERT_NE(xml.find(from), std::string::npos);
  xml.replace(xml.find(from), from.size(), "<capsule radius=\"0.05\" length=\"0.4\"/>");
  WriteText(urdf, xml);

  const Outcome status = Demoplan("status --dataset " + Quote(dataset_) + " --workdir " +
                                      Quote(root_ / "w"),
                                  120);
  EXPECT_NE(status.output.find("stale"), std::string::npos) << status.output;
  const Outcome rerun = Run(root_ / "w", "safeset");
  ASSERT_EQ(rerun.exit_code, 0) << rerun.output;
  const Outcome fresh = Run(root_ / "fresh", "safeset");
  ASSERT_EQ(fresh.exit_code, 0) << fresh.output;
  EXPECT_EQ(Hashes(root_ / "w").at("safeset"), Hashes(root_ / "fresh").at("safeset"));

  // A narrower joint limit is read by ingest as well.
  xml = ReadText(urdf);
  const std::string limit = "lower=\"-2.9\" upper=\"2.9\"";
  ASSERT_NE(xml.find(limit), std::string::npos);
  xml.replace(xml.find(limit), limit.size(), "lower=\"-2.8\" upper=\"2.9\"");
  WriteText(urdf, xml);
  const Outcome again = Run(root_ / "w", "safeset");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  fs::remove_all(root_ / "fresh");
  ASSERT_EQ(Run(root_ / "fresh", "safeset").exit_code, 0);
  EXPECT_EQ(Hashes(root_ / "w"), Hashes(root_ / "fresh"));
}

TEST_F(Faults, PlanStartsFromADeviceOrFifoAreRefusedBeforeReading) {
  ASSERT_EQ(Run(root_ / "w", "regions").exit_code, 0);
  for (const std::string& file : {std::string("/dev/zero"), (root_ / "fifo.csv").string()}) {
    if (file != "/dev/zero") ASSERT_EQ(::mkfifo(file.c_str(), 0644), 0);
    const Outcome o = Demoplan("plan --workdir " + Quote(root_ / "w") + " --from-file " + file, 30);
    EXPECT_EQ(o.exit_code, 2) << o.output;
    EXPECT_NE(o.output.find(file), std::string::npos) << o.output;
  }
  // --out replaces regular files only. The start: a demonstrated sample.
  const std::string csv = ReadText(dataset_ / "sessions" / "direct_01.csv");
  std::string row = csv.substr(csv.find('\n') + 1);
  row = row.substr(row.find(',') + 1);
  row = row.substr(0, row.find('\n'));
  fs::create_directories(root_ / "outdir");
  Outcome o = Demoplan("plan --workdir " + Quote(root_ / "w") + " --from " + row + " --out " +
                           Quote(root_ / "outdir"),
                       30);
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_NE(o.output.find("a folder"), std::string::npos) << o.output;
  EXPECT_TRUE(fs::is_directory(root_ / "outdir"));
  o = Demoplan("plan --workdir " + Quote(root_ / "w") + " --from " + row + " --out " +
                   Quote(root_ / "plan.csv"),
               30);
  EXPECT_EQ(o.exit_code, 0) << o.output;
  EXPECT_TRUE(fs::is_regular_file(root_ / "plan.csv"));
}

}  // namespace
}  // namespace demoplan::testing
