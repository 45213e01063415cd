// `demoplan assess`: the skill assessment of a run, as tables or JSON; with
// --dataset it runs the stages it needs first, with --session it scores new
// sessions against the run's assessment.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <thread>

#include "common/error.h"
#include "common/format.h"
#include "pipeline/cli.h"
#include "pipeline/cli_common.h"
#include "pipeline/driver.h"
#include "pipeline/log.h"
#include "pipeline/store.h"
#include "schemas/archive.h"
#include "schemas/assessment.h"
#include "stages/assess/assess.h"
#include "stages/denoise/denoise.h"
#include "stages/ingest/ingest.h"

namespace demoplan {

namespace {

namespace fs = std::filesystem;

// The score features, in the assessment's feature order.
std::vector<int> ScoreColumns(const Assessment& a) {
  std::vector<int> columns;
  for (std::size_t j = 0; j < a.agreement.size(); ++j) {
    if (a.agreement[j].in_score) columns.push_back(static_cast<int>(j));
  }
  return columns;
}

// Columns of text, each as wide as its widest cell; the first `left`
// columns left-aligned, the rest right-aligned.
void PrintColumns(const std::vector<std::vector<std::string>>& rows, std::size_t left, std::ostream& out) {
  std::vector<std::size_t> width;
  for (const auto& row : rows) {
    if (width.size() < row.size()) width.resize(row.size(), 0);
    for (std::size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
  }
  for (const auto& row : rows) {
    std::string line;
    for (std::size_t c = 0; c < row.size(); ++c) {
      const std::string pad(width[c] - row[c].size(), ' ');
      line += (c ? "  " : "") + (c < left ? row[c] + pad : pad + row[c]);
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    out << line << "\n";
  }
}

void PrintDemonstrators(const Assessment& a, std::ostream& out) {
  const auto columns = ScoreColumns(a);
  const bool supervised = std::isfinite(a.supervised_auc) || a.folds > 0;
  std::vector<std::string> header{"rank", "demonstrator", "label", "level", "sessions", "score"};
  if (supervised) header.push_back("supervised");
  for (int j : columns) header.push_back(a.feature_names[j]);
  std::vector<std::vector<std::string>> rows{header};
  for (const auto& d : a.demonstrators) {
    std::vector<std::string> row{std::to_string(d.rank), d.demonstrator, d.label.empty() ? "-" : d.label,
                                 d.level, std::to_string(d.sessions.size()), FixedOrDash(d.score)};
    if (supervised) row.push_back(FixedOrDash(d.supervised_score));
    for (int j : columns) row.push_back(ConvertedOrDash(d.features[j], "%.4g"));
    rows.push_back(row);
  }
  PrintColumns(rows, 4, out);
}

void PrintBreakdown(const Assessment& a, std::ostream& out) {
  const auto columns = ScoreColumns(a);
  std::vector<std::string> header{"demonstrator", "score"};
  for (int j : columns) header.push_back(a.feature_names[j]);
  std::vector<std::vector<std::string>> rows{header};
  for (const auto& d : a.demonstrators) {
    std::vector<std::string> row{d.demonstrator, FixedOrDash(d.score)};
    for (int j : columns) row.push_back(ConvertedOrDash(d.contributions[j], "%+.3f"));
    rows.push_back(row);
  }
  out << "\neach feature's share of the score (they add up to it):\n";
  PrintColumns(rows, 1, out);
}

void PrintAgreement(const Assessment& a, std::ostream& out) {
  std::vector<std::vector<std::string>> rows{
      {"feature", "in score", "reliability", "weight", "AUC", "rho(level)", "rho(rating)", "supervised w"}};
  for (const auto& g : a.agreement) {
    rows.push_back({g.name, g.in_score ? "yes" : "-", FixedOrDash(g.reliability), g.in_score ? FixedOrDash(g.weight) : "-",
                    FixedOrDash(g.auc), FixedOrDash(g.spearman_level), FixedOrDash(g.spearman_rating),
                    FixedOrDash(g.supervised_weight)});
  }
  rows.push_back({"combined score", "", "", "", FixedOrDash(a.auc), FixedOrDash(a.spearman_level), FixedOrDash(a.spearman_rating), ""});
  if (a.folds > 0) {
    rows.push_back({"supervised (held out)", "", "", "", FixedOrDash(a.supervised_auc),
                    FixedOrDash(a.supervised_spearman_level), FixedOrDash(a.supervised_spearman_rating), ""});
  }
  out << "\neach feature alone and combined";
  if (a.labelled()) {
    out << " (AUC: " << a.positive_label << " against " << a.levels.front() << "; signs fixed by meaning)";
  }
  out << ":\n";
  PrintColumns(rows, 2, out);
}

void PrintSessions(const Assessment& a, std::ostream& out) {
  std::vector<std::string> header{"session", "demonstrator", "rating", "score"};
  std::vector<int> columns;
  for (std::size_t j = 0; j < a.feature_names.size(); ++j) {
    bool measured = false;
    for (const auto& s : a.sessions) measured = measured || std::isfinite(s.features[j]);
    if (measured) columns.push_back(static_cast<int>(j)), header.push_back(a.feature_names[j]);
  }
  std::vector<std::vector<std::string>> rows{header};
  for (const auto& s : a.sessions) {
    std::vector<std::string> row{s.id, s.demonstrator, ConvertedOrDash(s.rating, "%.3g"), FixedOrDash(s.score)};
    for (int j : columns) row.push_back(ConvertedOrDash(s.features[j], "%.4g"));
    rows.push_back(row);
  }
  out << "\nsessions:\n";
  PrintColumns(rows, 2, out);
}

void PrintAssessment(const Assessment& a, bool sessions, std::ostream& out) {
  PrintDemonstrators(a, out);
  PrintBreakdown(a, out);
  PrintAgreement(a, out);
  if (sessions) PrintSessions(a, out);
  out << "\n" << a.summary << "\n";
  if (a.folds > 0) {
    out << "supervised: ordinal logistic model, leave one demonstrator out: accuracy "
        << FixedOrDash(a.accuracy) << " over " << a.folds << " held-out demonstrators\n";
  }
  if (!a.verdict.empty()) out << a.verdict << "\n";
  out << a.score_rule << "\n";
  for (const auto& n : a.info.value("notes", nlohmann::json::array())) out << "note: " << n.get<std::string>() << "\n";
}

nlohmann::json AssessmentJson(const Assessment& a) {
  nlohmann::json out = a.Metrics();
  out["demonstrators"] = a.Table();
  out["sessions"] = a.SessionTable();
  out["features"] = a.AgreementTable();
  out["feature_formulas"] = a.info.value("features", nlohmann::json::object());
  out["summary"] = a.summary;
  out["notes"] = a.info.value("notes", nlohmann::json::array());
  return out;
}

// Logs the stage lines of the run `assess --dataset` makes (standard
// output carries the assessment).
class StageLines : public RunObserver {
 public:
  void StageWarning(const std::string& stage, const std::string& text) override {
    Log().warn("{}: warning: {}", stage, text);
  }
  void StageFinished(const nlohmann::json& r) override {
    char line[160];
    std::snprintf(line, sizeof line, "%-11s %-8s %7.2f s", r.value("name", "").c_str(),
                  r.value("reused", false) ? "reused" : "computed", r.value("seconds", 0.0));
    Log().info("{}", line);
  }
};

// New session logs in the run's channel order, as logged.
Trajectories ReadNewSessions(const std::vector<std::string>& files, const std::string& demonstrator,
                             const Trajectories& run) {
  Trajectories t = SessionSubset(run, {});
  for (const auto& file : files) {
    const SessionLog log = ReadCsvSession(file, IngestOptions());
    Session s;
    s.id = fs::path(file).stem().string();
    s.file = file;
    s.demonstrator = demonstrator;
    s.time_s = log.time_s.array() - log.time_s[0];
    s.q.resize(log.values.rows(), run.channels());
    for (int c = 0; c < run.channels(); ++c) {
      const auto it = std::find(log.channels.begin(), log.channels.end(), run.channel_names[c]);
      if (it == log.channels.end()) {
        throw InputError(Place(file, 1), "lacks channel '" + run.channel_names[c] + "' of the assessed run");
      }
      s.q.col(c) = log.values.col(it - log.channels.begin());
    }
    for (std::size_t c = 0; c < log.channels.size(); ++c) {
      if (std::find(run.channel_names.begin(), run.channel_names.end(), log.channels[c]) == run.channel_names.end()) {
        throw InputError(Place(file, 1, static_cast<long>(c) + 2),
                         "channel '" + log.channels[c] + "' is not a channel of the assessed run");
      }
    }
    t.sessions.push_back(std::move(s));
  }
  return t;
}

int ScoreSessions(const std::string& workdir, const Assessment& a, const std::vector<std::string>& files,
                  const std::string& demonstrator, bool json) {
  const Artifact denoised = LatestStageArtifact(workdir, "denoise");
  const Trajectories run = Trajectories::FromArtifact(denoised);
  const Embeddings embeddings = Embeddings::FromArtifact(LatestStageArtifact(workdir, "embed." + a.embedding));
  ReusedOptions reused;
  reused.neighbours = NeighboursParams().Parse(a.info.value("neighbours", nlohmann::json::object()));
  reused.embed = EmbedParams().Parse(a.info.value("embed", nlohmann::json::object()));
  reused.residual = ResidualParams().Parse(a.info.value("residual", nlohmann::json::object()));
  const Trajectories logged = ReadNewSessions(files, demonstrator, run);
  // Denoised as the run's sessions were.
  const Trajectories sessions = Denoise(logged, DenoiseParams().Parse(denoised.header().params), SilentReporter());
  const NewSessionsScore s = ScoreNewSessions(a, run, embeddings, sessions, &logged, reused, SilentReporter());
  const DemonstratorSkill& d = s.skill;
  if (json) {
    nlohmann::json features = nlohmann::json::object(), contributions = nlohmann::json::object();
    for (std::size_t j = 0; j < a.feature_names.size(); ++j) {
      features[a.feature_names[j]] = NumberOrNull(d.features[j]);
      contributions[a.feature_names[j]] = NumberOrNull(d.contributions[j]);
    }
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& k : s.sessions) {
      nlohmann::json f = nlohmann::json::object();
      for (std::size_t j = 0; j < a.feature_names.size(); ++j) f[a.feature_names[j]] = NumberOrNull(k.features[j]);
      rows.push_back({{"session", k.id}, {"score", NumberOrNull(k.score)}, {"features", f}});
    }
    std::cout << nlohmann::json{{"demonstrator", d.demonstrator},
                                {"sessions", rows},
                                {"score", NumberOrNull(d.score)},
                                {"supervised_score", NumberOrNull(d.supervised_score)},
                                {"level", d.level},
                                {"rank_among_assessed", s.rank_among},
                                {"assessed", a.demonstrators.size()},
                                {"features", features},
                                {"contributions", contributions},
                                {"notes", s.notes}}
                     .dump(2)
              << "\n";
    return 0;
  }
  const auto columns = ScoreColumns(a);
  std::vector<std::string> header{"session", "score"};
  for (int j : columns) header.push_back(a.feature_names[j]);
  std::vector<std::vector<std::string>> rows{header};
  for (const auto& k : s.sessions) {
    std::vector<std::string> row{k.id, FixedOrDash(k.score)};
    for (int j : columns) row.push_back(ConvertedOrDash(k.features[j], "%.4g"));
    rows.push_back(row);
  }
  std::vector<std::string> total{d.demonstrator + " (all)", FixedOrDash(d.score)};
  for (int j : columns) total.push_back(ConvertedOrDash(d.features[j], "%.4g"));
  rows.push_back(total);
  std::vector<std::string> share{"share of the score", ""};
  for (int j : columns) share.push_back(ConvertedOrDash(d.contributions[j], "%+.3f"));
  rows.push_back(share);
  PrintColumns(rows, 1, std::cout);
  std::cout << "\n" << d.demonstrator << ": score " << FixedOrDash(d.score) << ", would rank " << s.rank_among << " of "
            << a.demonstrators.size() + 1 << " among the assessed demonstrators";
  if (std::isfinite(d.supervised_score)) {
    std::cout << "; supervised score " << FixedOrDash(d.supervised_score) << ", level " << d.level;
  }
  std::cout << "\n";
  for (const auto& n : s.notes) std::cout << "note: " << n << "\n";
  return 0;
}

}  // namespace

std::function<int()> SetupAssess(CLI::App& app) {
  auto request = std::make_shared<RunRequest>();
  auto json = std::make_shared<bool>(false);
  auto sessions = std::make_shared<bool>(false);
  auto files = std::make_shared<std::vector<std::string>>();
  auto demonstrator = std::make_shared<std::string>("new");
  request->workdir = kDefaultWorkdir;
  request->jobs = std::max(1u, std::thread::hardware_concurrency());
  app.add_option("--workdir", request->workdir, "the workdir of a run (with --dataset: where to run it)")
      ->capture_default_str();
  app.add_option("--dataset", request->dataset_dir,
                 "run the stages the assessment needs on this dataset first (reusing what is up to date)");
  app.add_option("--params", request->params.params_file, "with --dataset: YAML file of parameters");
  app.add_option("--set", request->params.sets, "with --dataset: override one parameter STAGE.PARAM=VALUE")
      ->allow_extra_args(false);
  app.add_option("--session", *files,
                 "score this session log (CSV) against the run's assessment; repeat for several sessions "
                 "of one demonstrator")
      ->allow_extra_args(false);
  app.add_option("--demonstrator", *demonstrator, "with --session: the demonstrator's name")->capture_default_str();
  app.add_flag("--sessions", *sessions, "also print every session's features");
  app.add_flag("--json", *json, "print the assessment as JSON");
  return [request, json, sessions, files, demonstrator]() {
    if (!request->dataset_dir.empty()) {
      request->until = "assess";
      StageLines observer;
      RunPipeline(DefaultStageGraph(), *request, observer);
    } else if (!request->params.params_file.empty() || !request->params.sets.empty()) {
      throw InputError("--set/--params", "parameters apply to a run: give --dataset too");
    }
    const Assessment a = Assessment::FromArtifact(LatestStageArtifact(request->workdir, "assess"));
    if (!files->empty()) return ScoreSessions(request->workdir, a, *files, *demonstrator, *json);
    if (*json) {
      std::cout << AssessmentJson(a).dump(2) << "\n";
    } else {
      PrintAssessment(a, *sessions, std::cout);
    }
    return 0;
  };
}

}  // namespace demoplan
