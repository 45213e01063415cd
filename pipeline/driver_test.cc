#include "pipeline/driver.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/error.h"
#include "pipeline/lock.h"
#include "pipeline/store.h"
#include "schemas/trajectories.h"

namespace demoplan {

StageDef EmbedIsomapStage();  // stages/embed/register_embed.cc
StageDef EmbedStisomapStage();

namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

namespace fs = std::filesystem;

// A world of test stages over `trajectories` artifacts:
//   source (reads the dataset's value.txt) -> scale -> offset
//   source -> copy
struct SourceOptions {
  int samples = 50;
};
struct ScaleOptions {
  double factor = 1.0;
  std::string note = "";  // does not change the output: early cutoff
};
struct OffsetOptions {
  double offset = 0.0;
};
struct CopyOptions {
  int unused = 0;
};

const ParamTable<SourceOptions>& SourceTable() {
  static const ParamTable<SourceOptions> t =
      ParamTable<SourceOptions>("source").Int("samples", &SourceOptions::samples, 2, 1e8, "rows");
  return t;
}
const ParamTable<ScaleOptions>& ScaleTable() {
  static const ParamTable<ScaleOptions> t = ParamTable<ScaleOptions>("scale")
                                                .Double("factor", &ScaleOptions::factor, -1e6, 1e6, "x")
                                                .String("note", &ScaleOptions::note, "free text");
  return t;
}
const ParamTable<OffsetOptions>& OffsetTable() {
  static const ParamTable<OffsetOptions> t = ParamTable<OffsetOptions>("offset").Double(
      "offset", &OffsetOptions::offset, -1e6, 1e6, "added");
  return t;
}
const ParamTable<CopyOptions>& CopyTable() {
  static const ParamTable<CopyOptions> t =
      ParamTable<CopyOptions>("copy").Int("unused", &CopyOptions::unused, 0, 10, "nothing");
  return t;
}

Trajectories Make(const Eigen::MatrixXd& q) {
  Trajectories t;
  t.dataset_name = "test";
  t.channel_names = {"a", "b"};
  t.channel_units = {"1", "1"};
  Session s;
  s.id = "s";
  s.time_s = Eigen::VectorXd::LinSpaced(q.rows(), 0, 1);
  s.q = q;
  t.sessions.push_back(s);
  t.summary = "rows " + std::to_string(q.rows());
  return t;
}

StageGraph TestGraph() {
  std::vector<StageDef> stages;
  StageDef source = MakeStage<SourceOptions>(
      "source", 1, {}, "trajectories", SourceTable(),
      [](const StageInputs& in, const SourceOptions& o, Reporter& r) {
        std::ifstream f(fs::path(in.dataset_dir) / "value.txt");
        double v = 0;
        f >> v;
        r.Progress(0.5, "reading");
        return Make(Eigen::MatrixXd::Constant(o.samples, 2, v)).ToArtifact();
      });
  source.reads_dataset = true;
  stages.push_back(source);
  stages.push_back(MakeStage<ScaleOptions>(
      "scale", 1, {"source"}, "trajectories", ScaleTable(),
      [](const StageInputs& in, const ScaleOptions& o, Reporter&) {
        Trajectories t = Trajectories::FromArtifact(in.at(0));
        return Make(t.Stacked() * o.factor).ToArtifact();
      }));
  stages.push_back(MakeStage<OffsetOptions>(
      "offset", 1, {"scale"}, "trajectories", OffsetTable(),
      [](const StageInputs& in, const OffsetOptions& o, Reporter&) {
        Trajectories t = Trajectories::FromArtifact(in.at(0));
        return Make(t.Stacked().array() + o.offset).ToArtifact();
      }));
  stages.push_back(MakeStage<CopyOptions>("copy", 1, {"source"}, "trajectories", CopyTable(),
                                          [](const StageInputs& in, const CopyOptions&, Reporter&) {
                                            return Trajectories::FromArtifact(in.at(0)).ToArtifact();
                                          }));
  return StageGraph(stages);
}

class RecordingObserver : public RunObserver {
 public:
  void Message(const std::string& text) override { messages.push_back(text); }
  void StageStarted(const std::string& stage, const std::string& reason) override {
    started.push_back(stage + ": " + reason);
  }
  std::vector<std::string> messages;
  std::vector<std::string> started;
};

class DriverTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("demoplan_driver_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_ / "dataset");
    std::ofstream(root_ / "dataset" / "value.txt") << "3\n";
    request_.dataset_dir = (root_ / "dataset").string();
    request_.workdir = (root_ / "work").string();
  }
  void TearDown() override { fs::remove_all(root_); }

  std::map<std::string, nlohmann::json> Run(std::vector<std::string> sets = {}) {
    request_.params.sets = std::move(sets);
    RecordingObserver observer;
    const RunResult result = RunPipeline(graph_, request_, observer);
    observer_ = observer;
    std::map<std::string, nlohmann::json> by_name;
    for (const auto& s : result.record["stages"]) by_name[s["name"]] = s;
    return by_name;
  }

  fs::path root_;
  StageGraph graph_ = TestGraph();
  RunRequest request_;
  RecordingObserver observer_;
};

TEST_F(DriverTest, SecondRunReusesEveryStage) {
  auto first = Run();
  for (const auto& [name, s] : first) EXPECT_TRUE(s["computed"].get<bool>()) << name;
  auto second = Run();
  for (const auto& [name, s] : second) {
    EXPECT_TRUE(s["reused"].get<bool>()) << name;
    EXPECT_EQ(s["key"], first[name]["key"]) << name;
  }
  // The run record on disk says the same.
  const auto record = Store(request_.workdir).LatestRunRecord();
  ASSERT_TRUE(record.has_value());
  for (const auto& s : (*record)["stages"]) EXPECT_TRUE(s["reused"].get<bool>());
}

TEST_F(DriverTest, ChangedParameterReRunsItsStageAndDependantsOnly) {
  Run();
  auto after = Run({"scale.factor=2"});
  EXPECT_TRUE(after["source"]["reused"].get<bool>());
  EXPECT_TRUE(after["copy"]["reused"].get<bool>());
  EXPECT_TRUE(after["scale"]["computed"].get<bool>());
  EXPECT_TRUE(after["offset"]["computed"].get<bool>());
  EXPECT_EQ(after["scale"]["reason"], "re-run (scale.factor 1.0 -> 2.0)");
  EXPECT_EQ(after["offset"]["param_diff"], nlohmann::json::array({"scale.factor 1.0 -> 2.0"}));
  ASSERT_FALSE(observer_.started.empty());
  EXPECT_EQ(observer_.started.front(), "scale: re-run (scale.factor 1.0 -> 2.0)");
}

TEST_F(DriverTest, UnchangedOutputStopsReExecutionDownstream) {
  Run();
  auto after = Run({"scale.note=hello"});
  EXPECT_TRUE(after["scale"]["computed"].get<bool>());
  EXPECT_TRUE(after["offset"]["reused"].get<bool>()) << "early cutoff failed";
}

TEST_F(DriverTest, ChangedDatasetReRunsFromTheSource) {
  Run();
  std::ofstream(root_ / "dataset" / "value.txt") << "4\n";
  auto after = Run();
  EXPECT_TRUE(after["source"]["computed"].get<bool>());
  EXPECT_EQ(after["source"]["reason"],
            "files changed: " + (fs::absolute(root_) / "dataset" / "value.txt").lexically_normal().string());
  EXPECT_TRUE(after["copy"]["computed"].get<bool>());
}

TEST_F(DriverTest, ParameterOrderInTheFileDoesNotChangeKeys) {
  const fs::path a = root_ / "a.yaml", b = root_ / "b.yaml";
  std::ofstream(a) << "scale:\n  factor: 2\n  note: x\noffset:\n  offset: 1\n";
  std::ofstream(b) << "offset.offset: 1.0\nscale.note: x\nscale.factor: 2.0\n";
  const nlohmann::json pa = ResolveParams(graph_, {a.string(), {}});
  const nlohmann::json pb = ResolveParams(graph_, {b.string(), {}});
  for (const auto& s : graph_.stages()) {
    EXPECT_EQ(CacheKey(s, StageParams(s, pa), {"h"}, {}), CacheKey(s, StageParams(s, pb), {"h"}, {}))
        << s.name;
  }
  request_.params.params_file = a.string();
  auto first = Run();
  request_.params.params_file = b.string();
  auto second = Run();
  for (const auto& [name, s] : second) EXPECT_TRUE(s["reused"].get<bool>()) << name;
}

TEST_F(DriverTest, BadParametersAreInputErrorsThatNameThem) {
  EXPECT_THAT([&] { ResolveParams(graph_, {"", {"scale.factr=2"}}); },
              ThrowsMessage<InputError>(HasSubstr("did you mean 'scale.factor'")));
  EXPECT_THROW(ResolveParams(graph_, {"", {"scale.factor=abc"}}), InputError);
  EXPECT_THROW(ResolveParams(graph_, {"", {"source.samples=1"}}), InputError);
  EXPECT_THROW(ResolveParams(graph_, {"", {"scale.factor"}}), InputError);
  const fs::path bad = root_ / "bad.yaml";
  std::ofstream(bad) << "scale:\n  factor: [1, 2\n";
  EXPECT_THAT([&] { ResolveParams(graph_, {bad.string(), {}}); },
              ThrowsMessage<InputError>(HasSubstr(bad.string() + ":")));
  const fs::path typo = root_ / "typo.yaml";
  std::ofstream(typo) << "scale:\n  factor: 2\n  nots: x\n";
  EXPECT_THAT([&] { ResolveParams(graph_, {typo.string(), {}}); },
              ThrowsMessage<InputError>(AllOf(HasSubstr(typo.string() + ":3"), HasSubstr("scale.note"))));
}

TEST_F(DriverTest, StaleLockIsReportedAndTakenOver) {
  fs::create_directories(request_.workdir);
  std::ofstream(fs::path(request_.workdir) / "lock")
      << R"({"pid": 999999, "host": "elsewhere", "since": "2026-01-01T00:00:00Z"})" << "\n";
  Run();
  bool reported = false;
  for (const auto& m : observer_.messages) {
    reported |= m.find("stale lock") != std::string::npos && m.find("999999") != std::string::npos;
  }
  EXPECT_TRUE(reported);
}

TEST_F(DriverTest, LiveLockStopsASecondRunWithAClearMessage) {
  WorkdirLock held(request_.workdir, 0, [](const std::string&) {});
  EXPECT_THAT([&] { Run(); },
              ThrowsMessage<InputError>(AllOf(HasSubstr("in use by another demoplan run"),
                                              HasSubstr("pid " + std::to_string(::getpid())))));
}

TEST_F(DriverTest, FlippedByteFailsVerifyAndLoading) {
  auto runs = Run();
  Store store(request_.workdir);
  int checked = 0;
  EXPECT_TRUE(store.Verify(&checked).empty());
  EXPECT_EQ(checked, 4);
  const std::string key = runs["offset"]["key"];
  const std::string path = store.PathFor("trajectories", key);
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(static_cast<std::streamoff>(fs::file_size(path) / 2));
  char c;
  f.seekg(static_cast<std::streamoff>(fs::file_size(path) / 2));
  f.get(c);
  f.seekp(static_cast<std::streamoff>(fs::file_size(path) / 2));
  f.put(static_cast<char>(c ^ 0x01));
  f.close();
  const auto problems = store.Verify(&checked);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].path, path);
  EXPECT_THROW(store.Get("trajectories", key), InputError);
  // The next run notices, recomputes that stage, and agrees with the clean run.
  auto again = Run();
  EXPECT_TRUE(again["offset"]["computed"].get<bool>());
  EXPECT_EQ(again["offset"]["content_hash"], runs["offset"]["content_hash"]);
  EXPECT_TRUE(store.Verify(&checked).empty());
}

// Kills a run with SIGKILL at many moments, including mid-write of a large
// artifact; after each, the next run must complete and agree with a clean
// run, and nothing in the store may be untrustworthy.
TEST_F(DriverTest, KillNineAtAnyMomentLeavesNothingTrustedWrongly) {
  const std::vector<std::string> sets = {"source.samples=400000"};
  RunRequest clean_request = request_;
  clean_request.workdir = (root_ / "clean").string();
  clean_request.params.sets = sets;
  RecordingObserver quiet;
  const RunResult clean = RunPipeline(graph_, clean_request, quiet);
  std::map<std::string, std::string> expected;
  for (const auto& s : clean.record["stages"]) expected[s["name"]] = s["content_hash"];

  request_.params.sets = sets;
  for (int delay_ms : {5, 20, 45, 80, 130, 200}) {
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      RecordingObserver silent;
      try {
        RunPipeline(graph_, request_, silent);
      } catch (...) {
      }
      ::_exit(0);
    }
    ::usleep(static_cast<useconds_t>(delay_ms) * 1000);
    ::kill(child, SIGKILL);
    int status = 0;
    ::waitpid(child, &status, 0);
    Store store(request_.workdir);
    int checked = 0;
    for (const auto& p : store.Verify(&checked)) {
      // An artifact without its digest is untrusted, which is the point.
      EXPECT_NE(p.problem.find("incomplete"), std::string::npos) << p.path << ": " << p.problem;
    }
  }
  RecordingObserver observer;
  const RunResult after = RunPipeline(graph_, request_, observer);
  for (const auto& s : after.record["stages"]) {
    EXPECT_EQ(s["content_hash"], expected[s["name"]]) << s["name"];
  }
  int checked = 0;
  EXPECT_TRUE(Store(request_.workdir).Verify(&checked).empty());
}

TEST_F(DriverTest, StatusSaysWhatIsStaleAndWhy) {
  nlohmann::json status = PipelineStatus(graph_, request_);
  EXPECT_FALSE(status["up_to_date"].get<bool>());
  Run();
  status = PipelineStatus(graph_, request_);
  EXPECT_TRUE(status["up_to_date"].get<bool>());
  request_.params.sets = {"offset.offset=5"};
  status = PipelineStatus(graph_, request_);
  for (const auto& s : status["stages"]) {
    if (s["name"] == "offset") {
      EXPECT_EQ(s["state"], "stale");
      EXPECT_EQ(s["reason"], "re-run (offset.offset 0.0 -> 5.0)");
    } else {
      EXPECT_EQ(s["state"], "up to date") << s["name"];
    }
  }
}

TEST_F(DriverTest, ParallelJobsGiveTheSameResult) {
  request_.jobs = 1;
  auto serial = Run();
  request_.workdir = (root_ / "parallel").string();
  request_.jobs = 3;
  auto parallel = Run();
  for (const auto& [name, s] : serial) EXPECT_EQ(s["key"], parallel[name]["key"]) << name;
}

TEST_F(DriverTest, UntilRunsOnlyWhatTheStageNeeds) {
  request_.until = "scale";
  auto runs = Run();
  EXPECT_EQ(runs.size(), 2u);
  EXPECT_TRUE(runs.count("source") && runs.count("scale"));
}

// A stage that reads the stage its parameter names, and one that reads a
// parameter only when another is on.
struct PickOptions {
  std::string from = "copy";
};
struct GateOptions {
  bool on = false;
  double level = 1.0;
};
const ParamTable<PickOptions>& PickTable() {
  static const ParamTable<PickOptions> t =
      ParamTable<PickOptions>("pick").Choice("from", &PickOptions::from, {"scale", "copy"}, "input");
  return t;
}
const ParamTable<GateOptions>& GateTable() {
  static const ParamTable<GateOptions> t = ParamTable<GateOptions>("gate")
                                               .Bool("on", &GateOptions::on, "add the level")
                                               .Double("level", &GateOptions::level, -1e6, 1e6, "added when on");
  return t;
}

StageGraph SelectingGraph() {
  std::vector<StageDef> stages = TestGraph().stages();
  stages.push_back(MakeStage<PickOptions>("pick", 1, {"{pick.from}"}, "trajectories", PickTable(),
                                          [](const StageInputs& in, const PickOptions&, Reporter&) {
                                            return Trajectories::FromArtifact(in.at(0)).ToArtifact();
                                          }));
  StageDef gate = MakeStage<GateOptions>(
      "gate", 1, {"copy"}, "trajectories", GateTable(),
      [](const StageInputs& in, const GateOptions& o, Reporter&) {
        Trajectories t = Trajectories::FromArtifact(in.at(0));
        return Make(t.Stacked().array() + (o.on ? o.level : 0.0)).ToArtifact();
      });
  gate.reads_param = [](const std::string& name, const nlohmann::json& p) {
    return name != "gate.level" || p.at("gate.on").get<bool>();
  };
  stages.push_back(gate);
  return StageGraph(stages);
}

TEST(StageGraph, ASelectedInputIsBoundToTheStageItsParameterNames) {
  const StageGraph graph = SelectingGraph();
  EXPECT_FALSE(graph.bound());
  // Unbound, pick may read either stage.
  const auto up = graph.Upstream("pick");
  EXPECT_NE(std::find(up.begin(), up.end(), "scale"), up.end());
  EXPECT_NE(std::find(up.begin(), up.end(), "copy"), up.end());
  nlohmann::json resolved = ResolveParams(graph, {});
  resolved["pick.from"] = "scale";
  const StageGraph bound = graph.Bind(resolved);
  EXPECT_TRUE(bound.bound());
  EXPECT_EQ(bound.Get("pick").inputs, std::vector<std::string>{"scale"});
  EXPECT_EQ(bound.Upstream("pick"), (std::vector<std::string>{"source", "scale", "pick"}));
  const auto down = bound.Downstream("copy");
  EXPECT_EQ(std::find(down.begin(), down.end(), "pick"), down.end());
}

TEST(StageGraph, ATemplateMustNameOneOfTheStagesChoiceParameters) {
  std::vector<StageDef> stages = TestGraph().stages();
  stages.push_back(MakeStage<CopyOptions>("bad", 1, {"{copy.unused}"}, "trajectories", CopyTable(),
                                          [](const StageInputs& in, const CopyOptions&, Reporter&) {
                                            return Trajectories::FromArtifact(in.at(0)).ToArtifact();
                                          }));
  EXPECT_THROW(StageGraph{stages}, std::logic_error);
}

TEST(StageGraph, AParameterAStageDoesNotReadIsLeftOutOfItsParameters) {
  const StageGraph graph = SelectingGraph();
  nlohmann::json resolved = ResolveParams(graph, {});
  EXPECT_EQ(StageParams(graph.Get("gate"), resolved), nlohmann::json({{"gate.on", false}}));
  resolved["gate.on"] = true;
  EXPECT_EQ(StageParams(graph.Get("gate"), resolved),
            nlohmann::json({{"gate.on", true}, {"gate.level", 1.0}}));
}

// Exact MDS draws the rows it keeps for the residual with the seed: both
// parameters are in its key, and landmark mode's are not read there.
TEST(StageGraph, ExactEmbeddingReadsTheParametersOfItsKeptRows) {
  for (const StageDef& def : {EmbedIsomapStage(), EmbedStisomapStage()}) {
    nlohmann::json p = {{"embed.landmarks", 0}};
    EXPECT_TRUE(def.reads_param("embed.dims", p));
    EXPECT_TRUE(def.reads_param("embed.residual_sources", p));
    EXPECT_TRUE(def.reads_param("embed.seed", p));
    EXPECT_FALSE(def.reads_param("embed.landmark_partners", p));
    EXPECT_FALSE(def.reads_param("embed.exact_limit", p));
    p["embed.landmarks"] = 300;
    EXPECT_FALSE(def.reads_param("embed.residual_sources", p));
    EXPECT_TRUE(def.reads_param("embed.landmark_partners", p));
    EXPECT_TRUE(def.reads_param("embed.seed", p));
    p["embed.landmarks"] = "auto";
    EXPECT_TRUE(def.reads_param("embed.residual_sources", p));
  }
}

TEST_F(DriverTest, SelectedInputsAndUnreadParametersReRunOnlyWhatReadsThem) {
  graph_ = SelectingGraph();
  Run();
  // pick reads copy: a new scale factor does not reach it, nor does a level
  // the gate does not read.
  auto after = Run({"scale.factor=2", "gate.level=5"});
  EXPECT_TRUE(after["scale"]["computed"].get<bool>());
  EXPECT_TRUE(after["pick"]["reused"].get<bool>());
  EXPECT_TRUE(after["gate"]["reused"].get<bool>());
  auto picked = Run({"scale.factor=2", "gate.level=5", "pick.from=scale"});
  EXPECT_TRUE(picked["pick"]["computed"].get<bool>());
  EXPECT_EQ(picked["pick"]["inputs"][0], after["scale"]["content_hash"]);
  EXPECT_EQ(picked["pick"]["param_diff"], nlohmann::json::array({"pick.from copy -> scale"}));
  auto on = Run({"scale.factor=2", "gate.level=5", "pick.from=scale", "gate.on=true"});
  EXPECT_TRUE(on["gate"]["computed"].get<bool>());
  auto level = Run({"scale.factor=2", "gate.level=6", "pick.from=scale", "gate.on=true"});
  EXPECT_TRUE(level["gate"]["computed"].get<bool>());
  EXPECT_EQ(level["gate"]["param_diff"], nlohmann::json::array({"gate.level 5.0 -> 6.0"}));
  EXPECT_TRUE(level["pick"]["reused"].get<bool>());
}

}  // namespace
}  // namespace demoplan
