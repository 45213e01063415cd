// Inputs fuzzing found that crash or hang libhdf5 1.10 itself (corpus/hdf5,
// README there): `demoplan run` on a dataset holding one ends in exit 2 with
// a message naming the file, whether the dataset names it in dataset.yaml
// or is a folder whose manifest is inferred, and leaves nothing in the store.

#include <gtest/gtest.h>

#include "testing/hostile_fixture.h"

namespace demoplan::testing {
namespace {

struct Finding {
  std::string file, message, args;
};

const Finding kFindings[] = {
    {"accum_read_null_memcpy.h5",
     ": libhdf5 crashed reading this file (signal 11, SIGSEGV); the file is malformed", ""},
    {"visit_over_10s.h5", ": libhdf5 did not finish reading this file within 2 s",
     " --set ingest.hdf5_read_s=2"},
};

class Hdf5Findings : public ScratchTest {
 protected:
  void ExpectRefused(const fs::path& dataset, const fs::path& file, const Finding& f) {
    const fs::path work = root_ / "work";
    const Outcome o = Demoplan("run --quiet --dataset " + Quote(dataset) + " --workdir " +
                                   Quote(work) + f.args,
                               120);
    EXPECT_EQ(o.exit_code, 2) << o.output;
    EXPECT_NE(o.output.find(file.string() + f.message), std::string::npos) << o.output;
    EXPECT_EQ(o.output.find("internal error"), std::string::npos) << o.output;
    EXPECT_TRUE(Temporaries(root_).empty());
    std::error_code ec;
    for (auto it = fs::recursive_directory_iterator(work, ec);
         !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
      EXPECT_NE(it->path().extension(), ".h5") << "an artifact was written: " << it->path();
    }
    fs::remove_all(work, ec);
  }
};

TEST_F(Hdf5Findings, NamedInTheManifestBesideACsvSession) {
  for (const Finding& f : kFindings) {
    SCOPED_TRACE(f.file);
    const fs::path dir = root_ / "named";
    fs::remove_all(dir);
    WriteDataset(dir, {"s0.csv", f.file});
    fs::copy_file(fs::path(DEMOPLAN_SOURCE_DIR) / "tests/fuzz/corpus/hdf5" / f.file, dir / f.file);
    ExpectRefused(dir, dir / f.file, f);
  }
}

TEST_F(Hdf5Findings, InAFolderWithoutManifest) {
  for (const Finding& f : kFindings) {
    SCOPED_TRACE(f.file);
    const fs::path dir = root_ / "inferred";
    fs::remove_all(dir);
    fs::create_directories(dir);
    fs::copy_file(fs::path(DEMOPLAN_SOURCE_DIR) / "tests/fuzz/corpus/hdf5" / f.file, dir / f.file);
    ExpectRefused(dir, dir / f.file, f);
  }
}

}  // namespace
}  // namespace demoplan::testing
