#ifndef DEMOPLAN_STAGES_INGEST_INGEST_TEST_SUPPORT_H_
#define DEMOPLAN_STAGES_INGEST_INGEST_TEST_SUPPORT_H_

// What the ingest tests share: a dataset folder of each test's own, and
// running ingest to its error.

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "common/error.h"
#include "stages/ingest/ingest.h"

namespace demoplan::testing {

// A dataset folder of its own for each test.
class Dataset {
 public:
  Dataset() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           (std::string("demoplan_ingest_") + info->test_suite_name() + "_" + info->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  ~Dataset() { std::filesystem::remove_all(dir_); }
  std::string dir() const { return dir_.string(); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::string Write(const std::string& name, const std::string& text) const {
    std::filesystem::create_directories((dir_ / name).parent_path());
    std::ofstream(dir_ / name, std::ios::binary) << text;
    return Path(name);
  }
  // A manifest with two channels a, b and the given sessions block.
  void Manifest(const std::string& sessions, const std::string& extra = "") const {
    Write("dataset.yaml", "name: toy\n" + extra +
                              "channels:\n  - {name: a, unit: rad}\n  - {name: b, unit: rad}\n"
                              "sessions:\n" +
                              sessions);
  }

 private:
  std::filesystem::path dir_;
};

// Runs ingest and returns the InputError's message ("" when none).
inline std::string IngestError(const Dataset& d, const IngestOptions& options = {}) {
  try {
    IngestDataset(d.dir(), options, SilentReporter());
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// Runs a Python 3 script (Debian's, with h5py and rosbag) with arguments;
// returns its exit code.
inline int RunPython(const std::string& script_path, const std::string& args) {
  const std::string command =
      std::string(DEMOPLAN_PYTHON3) + " '" + script_path + "' " + args + " 2>&1";
  return std::system(command.c_str());
}

}  // namespace demoplan::testing

#define EXPECT_CONTAINS(text, part) \
  EXPECT_NE(std::string(text).find(part), std::string::npos) << "message: " << (text)

#endif  // DEMOPLAN_STAGES_INGEST_INGEST_TEST_SUPPORT_H_
