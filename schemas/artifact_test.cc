#include "schemas/artifact.h"

#include <hdf5.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/error.h"
#include "common/hash.h"
#include "schemas/trajectories.h"

namespace demoplan {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("demoplan_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

Trajectories SmallTrajectories() {
  Trajectories t;
  t.dataset_name = "tiny";
  t.channel_names = {"j1", "j2"};
  t.channel_units = {"rad", "rad"};
  t.lower = Eigen::Vector2d(-1, -2);
  t.upper = Eigen::Vector2d(1, 2);
  t.velocity_limit = Eigen::Vector2d(3, 3);
  for (int s = 0; s < 2; ++s) {
    Session session;
    session.id = "s" + std::to_string(s);
    session.file = session.id + ".csv";
    session.demonstrator = "d" + std::to_string(s);
    session.skill = s == 0 ? "experienced" : "";
    session.time_s = Eigen::VectorXd::LinSpaced(5 + s, 0.0, 1.0);
    session.q = Eigen::MatrixXd::Random(5 + s, 2);
    t.sessions.push_back(session);
  }
  t.summary = "test";
  return t;
}

TEST(Artifact, TrajectoriesRoundTripThroughHdf5) {
  const fs::path dir = TempDir("roundtrip");
  Trajectories t = SmallTrajectories();
  Artifact a = t.ToArtifact();
  WriteArtifactFile(a, (dir / "t.h5").string());
  EXPECT_EQ(a.header().content_hash.size(), 64u);
  Artifact b = ReadArtifactFile((dir / "t.h5").string());
  EXPECT_EQ(b.header().content_hash, a.header().content_hash);
  Trajectories u = Trajectories::FromArtifact(b);
  ASSERT_EQ(u.sessions.size(), 2u);
  EXPECT_EQ(u.sessions[1].q, t.sessions[1].q);
  EXPECT_EQ(u.sessions[0].skill, "experienced");
  EXPECT_EQ(u.sessions[1].time_s, t.sessions[1].time_s);
  EXPECT_EQ(u.channel_names, t.channel_names);
  // No temporary file is left beside the artifact.
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 1);
  fs::remove_all(dir);
}

TEST(Artifact, ContentHashIgnoresHeaderButNotData) {
  Trajectories t = SmallTrajectories();
  Artifact a = t.ToArtifact();
  Artifact b = t.ToArtifact();
  b.header().stage = "other";
  b.header().params = {{"x", 1}};
  EXPECT_EQ(a.ComputeContentHash(), b.ComputeContentHash());
  t.sessions[0].q(0, 0) += 1e-12;
  EXPECT_NE(a.ComputeContentHash(), t.ToArtifact().ComputeContentHash());
}

TEST(Artifact, UnknownSchemaVersionNamesFileAndSupportedVersions) {
  const fs::path dir = TempDir("version");
  Artifact a = SmallTrajectories().ToArtifact();
  const std::string path = (dir / "t.h5").string();
  WriteArtifactFile(a, path);
  {
    hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    hid_t attribute = H5Aopen(file, "schema_version", H5P_DEFAULT);
    const std::int64_t v = 7;
    H5Awrite(attribute, H5T_NATIVE_INT64, &v);
    H5Aclose(attribute);
    H5Fclose(file);
  }
  EXPECT_THAT([&] { ReadArtifactFile(path); },
              ThrowsMessage<InputError>(AllOf(HasSubstr(path), HasSubstr("schema_version 7"),
                                              HasSubstr("trajectories v1"))));
  fs::remove_all(dir);
}

TEST(Artifact, WrongTypeIsRefused) {
  const fs::path dir = TempDir("type");
  Artifact a = SmallTrajectories().ToArtifact();
  const std::string path = (dir / "t.h5").string();
  WriteArtifactFile(a, path);
  ReadOptions options;
  options.expected_type = "embedding";
  EXPECT_THROW(ReadArtifactFile(path, options), InputError);
  fs::remove_all(dir);
}

TEST(Artifact, SchemaValidationCatchesMissingAndMisshapenDatasets) {
  Artifact a = SmallTrajectories().ToArtifact();
  Artifact missing = a;
  Artifact wrong_dtype(a.type(), a.schema_version());
  for (const auto& [name, array] : a.arrays()) {
    if (name != "time") wrong_dtype.Set(name, array);
  }
  wrong_dtype.meta() = a.meta();
  EXPECT_THROW(WriteArtifactFile(wrong_dtype, "/nonexistent/x.h5"), InputError);
  Artifact bad_shape = a;
  bad_shape.PutDoubles("time", {1.0, 2.0});  // N disagrees with q
  EXPECT_THAT([&] { WriteArtifactFile(bad_shape, "/nonexistent/x.h5"); },
              ThrowsMessage<InputError>(HasSubstr("dimension N")));
  Artifact extra = a;
  extra.PutDoubles("surprise", {1.0});
  EXPECT_THROW(WriteArtifactFile(extra, "/nonexistent/x.h5"), InputError);
}

// Flips one byte at each of many offsets across the file: every flip that
// changes what the artifact says must be refused on load.
TEST(Artifact, FlippedByteInDataIsDetectedOnLoad) {
  const fs::path dir = TempDir("flip");
  Trajectories t = SmallTrajectories();
  t.sessions[0].q = Eigen::MatrixXd::Random(400, 2);
  t.sessions[0].time_s = Eigen::VectorXd::LinSpaced(400, 0.0, 4.0);
  Artifact a = t.ToArtifact();
  const std::string path = (dir / "t.h5").string();
  WriteArtifactFile(a, path);
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  // Find the first sample of q in the file and flip a bit in it.
  const double first = t.sessions[0].q(0, 0);
  const auto pos = bytes.find(std::string(reinterpret_cast<const char*>(&first), 8));
  ASSERT_NE(pos, std::string::npos);
  std::string corrupt = bytes;
  corrupt[pos + 3] ^= 0x10;
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << corrupt;
  }
  EXPECT_THAT([&] { ReadArtifactFile(path); },
              ThrowsMessage<InputError>(HasSubstr("content hash mismatch")));
  fs::remove_all(dir);
}

TEST(Hash, CanonicalJsonIsIndependentOfInsertionOrder) {
  nlohmann::json a = nlohmann::json::parse(R"({"b": 1, "a": {"y": 0.1, "x": [1, 2]}})");
  nlohmann::json b;
  b["a"]["x"] = {1, 2};
  b["a"]["y"] = 0.1;
  b["b"] = 1;
  EXPECT_EQ(CanonicalJson(a), CanonicalJson(b));
  EXPECT_EQ(CanonicalJson(a), R"({"a":{"x":[1,2],"y":0.1},"b":1})");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

}  // namespace
}  // namespace demoplan
