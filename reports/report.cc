#include "reports/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <future>
#include <map>
#include <set>

#include "reports/figures.h"
#include "reports/html.h"
#include "reports/plot.h"
#include "reports/report_assessment.h"
#include "schemas/error.h"

namespace demoplan {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Num(double v, int decimals = 3) {
  if (!std::isfinite(v)) return "-";
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, v);
  return buffer;
}

std::string JsonNum(const nlohmann::json& j, int decimals = 3) {
  return j.is_number() ? Num(j.get<double>(), decimals) : "-";
}

nlohmann::json NumberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

std::string Percent(double fraction) { return std::isfinite(fraction) ? Num(100 * fraction, 1) + " %" : "-"; }

std::string SessionLabel(const Session& s) {
  std::string label = s.id;
  std::string extra = s.demonstrator;
  if (!s.skill.empty()) extra += (extra.empty() ? "" : ", ") + s.skill;
  if (!extra.empty()) label += " (" + extra + ")";
  return label;
}

std::vector<std::string> SessionLabels(const Trajectories& t) {
  std::vector<std::string> labels;
  for (const auto& s : t.sessions) labels.push_back(SessionLabel(s));
  return labels;
}

// The embedded samples of every session, in time order, as 2-D paths
// (columns c0, c1 of the embedding).
SessionPaths PathsIn(const MethodEmbedding& e, const Trajectories& t, int c0 = 0, int c1 = 1) {
  const std::vector<int> session_of = t.SessionOfSample();
  const int sessions = static_cast<int>(t.sessions.size());
  std::vector<std::vector<std::pair<std::int64_t, Eigen::Index>>> members(sessions);
  for (Eigen::Index p = 0; p < static_cast<Eigen::Index>(e.point_index.size()); ++p) {
    const std::int64_t row = e.point_index[p];
    if (row < 0 || row >= static_cast<std::int64_t>(session_of.size())) continue;
    members[session_of[row]].push_back({row, p});
  }
  SessionPaths paths;
  paths.labels = SessionLabels(t);
  for (int s = 0; s < sessions; ++s) {
    std::sort(members[s].begin(), members[s].end());
    Eigen::MatrixX2d path(static_cast<Eigen::Index>(members[s].size()), 2);
    for (std::size_t i = 0; i < members[s].size(); ++i) {
      const Eigen::Index p = members[s][i].second;
      path(static_cast<Eigen::Index>(i), 0) = e.coords(p, c0);
      path(static_cast<Eigen::Index>(i), 1) = c1 < e.coords.cols() ? e.coords(p, c1) : 0.0;
    }
    paths.paths.push_back(path);
  }
  return paths;
}

// The planned paths the figures show: the first `count` that succeeded.
std::vector<const Plan*> ShownPlans(const Plans* plans, int count) {
  std::vector<const Plan*> shown;
  if (plans == nullptr) return shown;
  for (const Plan& p : plans->plans) {
    if (static_cast<int>(shown.size()) >= count) break;
    if (p.succeeded() && p.samples() > 0) shown.push_back(&p);
  }
  return shown;
}

std::string PlanLabel(const Plan& p) {
  return "plan from " + (p.start_label.empty() ? p.start_kind : p.start_label);
}

// Configurations projected onto the first two SVD axes.
Eigen::MatrixX2d ProjectSvd(const MethodEmbedding& svd, const Eigen::MatrixXd& q) {
  Eigen::MatrixX2d out(q.rows(), 2);
  if (svd.mean.size() != q.cols() || svd.components.rows() < 2 || svd.components.cols() != q.cols()) {
    out.setConstant(kNaN);
    return out;
  }
  const Eigen::MatrixXd centred = q.rowwise() - svd.mean.transpose();
  out = centred * svd.components.topRows(2).transpose();
  return out;
}

const std::vector<std::string> kMethods = {"svd", "isomap", "stisomap"};

struct RenderedFigure {
  std::string file;
  std::string caption;
  int width = 0, height = 0;
  std::vector<std::uint8_t> png;
};

struct FigureJob {
  std::string file;
  std::string caption;
  std::function<cv::Mat()> draw;
};

std::string Short(const std::string& hash) { return hash.size() > 12 ? hash.substr(0, 12) : hash; }

std::string ParamText(const nlohmann::json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  return v.dump();
}

}  // namespace

bool ReportOptions::Check(std::string* error) const {
  if (plans_shown < 0) {
    *error = "report.plans_shown = " + std::to_string(plans_shown) + ": must be >= 0";
    return false;
  }
  if (links_shown < 0) {
    *error = "report.links_shown = " + std::to_string(links_shown) + ": must be >= 0";
    return false;
  }
  return true;
}

const ParamTable<ReportOptions>& ReportParams() {
  static const ParamTable<ReportOptions> table =
      ParamTable<ReportOptions>("report")
          .Int("plans_shown", &ReportOptions::plans_shown, 0, 1000,
               "planned paths drawn in the figures (the first that succeeded)")
          .Int("links_shown", &ReportOptions::links_shown, 0, 10'000'000,
               "ST-Isomap correspondences drawn in the SVD figure, thinned evenly beyond this");
  return table;
}

InputProvenance ProvenanceOf(const std::string& stage, const Artifact& artifact) {
  InputProvenance p;
  p.stage = stage;
  p.type = artifact.type();
  p.schema_version = artifact.schema_version();
  p.header = artifact.header();
  // The cache key the artifact records, not its file's name: the same
  // artifact made by `demoplan stage` under a workflow engine's file name
  // gives the same report.
  p.key = artifact.header().key;
  if (p.key.empty() && !artifact.source().empty()) {
    p.key = std::filesystem::path(artifact.source()).stem().string();
  }
  p.summary = artifact.meta().value("summary", "");
  return p;
}

nlohmann::json SummaryJson(const ReportInputs& in) {
  nlohmann::json j = nlohmann::json::object();
  j["dataset"] = in.trajectories != nullptr ? in.trajectories->dataset_name : "";
  nlohmann::json rv = nlohmann::json::object(), by_group = nlohmann::json::object(),
                 elbow = nlohmann::json::object(), se = nlohmann::json::object();
  if (in.residuals != nullptr) {
    for (const auto& [m, res] : in.residuals->methods) {
      rv[m] = res.overall.r;
      elbow[m] = res.overall.elbow;
      se[m] = res.overall.standard_error;
      for (const auto& [g, curve] : res.by_group) by_group[g][m] = curve.r;
    }
  }
  j["residual_variance"] = rv;
  j["residual_variance_stderr"] = se;
  j["residual_variance_by_group"] = by_group;
  j["elbow"] = elbow;

  nlohmann::json regions = {{"count", nullptr}, {"coverage", nullptr}, {"invariant_violations", nullptr}};
  if (in.regions != nullptr) {
    const nlohmann::json& inv = in.regions->invariants;
    regions = {{"count", in.regions->count()},
               {"coverage", inv.value("coverage", nlohmann::json())},
               {"invariant_violations", inv.value("violations", nlohmann::json())},
               {"safe_cells", inv.value("safe_cells", nlohmann::json())},
               {"unreachable_cells", inv.value("unreachable_cells", nlohmann::json())},
               {"embedding", in.regions->embedding},
               {"safe_set_model", in.regions->model}};
  }
  j["regions"] = regions;

  nlohmann::json plans = {{"attempted", 0}, {"succeeded", 0}, {"margins", nlohmann::json::object()},
                          {"lengths", nlohmann::json::object()}};
  if (in.plans != nullptr) {
    const nlohmann::json& m = in.plans->metrics;
    std::vector<nlohmann::json> margins, lengths;
    for (const Plan& p : in.plans->plans) {
      if (!p.succeeded()) continue;
      margins.push_back(NumberOrNull(p.margin));
      lengths.push_back(NumberOrNull(p.path_length));
    }
    nlohmann::json margin = m.value("margin", nlohmann::json::object());
    margin["plans"] = margins;
    nlohmann::json length = m.value("path_length", nlohmann::json::object());
    length["plans"] = lengths;
    // Without a robot model there is no margin to report: say so rather
    // than print a column of nulls.
    const std::string limits = m.value("joint_limits", "");
    const bool no_limits = limits == "no joint limits";
    const nlohmann::json ratio = m.value("length_ratio_to_own_demonstration", nlohmann::json::object());
    plans = {{"attempted", m.value("attempted", static_cast<long long>(in.plans->plans.size()))},
             {"succeeded", m.value("succeeded", 0)},
             {"refused", m.value("refused", 0)},
             {"failed", m.value("failed", 0)},
             {"success_rate", m.value("success_rate", nlohmann::json())},
             {"policy", m.value("policy", "")},
             {"demonstration_starts", m.value("demonstration_starts", nlohmann::json::object())},
             {"random_starts", m.value("random_starts", nlohmann::json::object())},
             {"length_ratio_to_own_demonstration",
              {{"median", ratio.value("median", nlohmann::json())}, {"max", ratio.value("max", nlohmann::json())}}},
             {"max_joint_step", m.value("max_joint_step", nlohmann::json::object())},
             {"joint_limits", limits},
             {"margins", no_limits ? nlohmann::json("no joint limits") : margin},
             {"margin_fractions", no_limits ? nlohmann::json("no joint limits")
                                            : m.value("margin_fraction", nlohmann::json::object())},
             {"lengths", length}};
  }
  j["plans"] = plans;

  j["assessment"] = in.assessment != nullptr ? in.assessment->Table() : nlohmann::json::array();
  if (in.assessment != nullptr) j["assessment_metrics"] = AssessmentMetricsJson(*in.assessment);
  return j;
}

Report RunReport(const ReportInputs& in, const ReportOptions& options, Reporter& reporter) {
  reporter.Progress(0.0, "preparing figures");
  const Trajectories* traj = in.trajectories;
  const Embeddings* emb = in.embeddings;
  const std::vector<const Plan*> shown = ShownPlans(in.plans, options.plans_shown);
  const std::string planning =
      in.lift != nullptr ? in.lift->embedding : in.regions != nullptr ? in.regions->embedding : "";
  auto r2 = [&](const std::string& method, const std::string& group = "") -> double {
    if (in.residuals == nullptr) return kNaN;
    auto it = in.residuals->methods.find(method);
    if (it == in.residuals->methods.end()) return kNaN;
    const ResidualCurve* c = &it->second.overall;
    if (!group.empty()) {
      auto g = it->second.by_group.find(group);
      if (g == it->second.by_group.end()) return kNaN;
      c = &g->second;
    }
    return c->r.size() >= 2 ? c->r[1] : kNaN;
  };

  std::vector<FigureJob> jobs;
  std::vector<std::string> missing;
  const bool have_embeddings = traj != nullptr && emb != nullptr;

  // Fig. 5: the embeddings side by side.
  if (have_embeddings) {
    jobs.push_back({"fig5_embeddings.png",
                    "Figure 5. The two-dimensional embeddings of the demonstrations by SVD, Isomap and "
                    "ST-Isomap, a colour per session (the same in every figure); circles mark starts, "
                    "squares ends.",
                    [&] {
                      std::vector<EmbeddingPanel> panels;
                      for (const auto& m : kMethods) {
                        auto it = emb->methods.find(m);
                        if (it == emb->methods.end()) continue;
                        const double r = r2(m);
                        panels.push_back({MethodTitle(m) + (std::isfinite(r) ? "  (R(2) = " + Num(r) + ")" : ""),
                                          PathsIn(it->second, *traj)});
                      }
                      return EmbeddingsFigure(panels, SessionLabels(*traj));
                    }});
  } else {
    missing.push_back("the embeddings (denoise, embed.svd, embed.isomap, embed.stisomap)");
  }

  // Fig. 4: SVD projection, ST-Isomap correspondences, planned paths.
  if (have_embeddings && emb->methods.count("svd")) {
    jobs.push_back({"fig4_projection.png",
                    "Figure 4. The 2-D SVD projection of the demonstrations (a colour per session) with "
                    "the ST-Isomap correspondences as thin red links and planned paths (lifted to joint "
                    "space, then projected) as green squares.",
                    [&] {
                      const MethodEmbedding& svd = emb->methods.at("svd");
                      ProjectionFigureData data;
                      data.title = "SVD projection with ST-Isomap correspondences and planned paths";
                      data.sessions = PathsIn(svd, *traj);
                      if (in.graphs != nullptr && in.graphs->methods.count("stisomap")) {
                        const NeighbourGraph& g = in.graphs->methods.at("stisomap");
                        std::map<std::int64_t, Eigen::Index> svd_row;
                        for (Eigen::Index p = 0; p < static_cast<Eigen::Index>(svd.point_index.size()); ++p) {
                          svd_row[svd.point_index[p]] = p;
                        }
                        const std::size_t total = g.correspondences.size();
                        const std::size_t limit = static_cast<std::size_t>(options.links_shown);
                        const double stride = total > limit && limit > 0 ? static_cast<double>(total) / limit : 1.0;
                        for (double k = 0; limit > 0 && k < static_cast<double>(total); k += stride) {
                          const auto& pair = g.correspondences[static_cast<std::size_t>(k)];
                          auto row = [&](std::int64_t v) -> std::int64_t {
                            return v >= 0 && v < static_cast<std::int64_t>(g.point_index.size())
                                       ? g.point_index[v] : -1;
                          };
                          auto a = svd_row.find(row(pair[0])), b = svd_row.find(row(pair[1]));
                          if (a == svd_row.end() || b == svd_row.end()) continue;
                          data.links.push_back({svd.coords(a->second, 0), svd.coords(a->second, 1),
                                                svd.coords(b->second, 0), svd.coords(b->second, 1)});
                        }
                      }
                      for (const Plan* p : shown) data.plans.push_back({PlanLabel(*p), ProjectSvd(svd, p->q)});
                      return ProjectionFigure(data);
                    }});
  }

  // Fig. 6: the Delaunay triangulation of the planning space.
  if (in.lift != nullptr) {
    jobs.push_back({"fig6_triangulation.png",
                    "Figure 6. The Delaunay triangulation of the " + std::to_string(in.lift->vertices()) +
                        " planning-space vertices (" + std::to_string(in.lift->points()) +
                        " demonstration points) in the " + MethodTitle(in.lift->embedding) +
                        " embedding; a planned point is lifted by the barycentric weights of its triangle.",
                    [&] {
                      SessionPaths sessions;
                      if (have_embeddings && emb->methods.count(in.lift->embedding)) {
                        sessions = PathsIn(emb->methods.at(in.lift->embedding), *traj);
                      }
                      return TriangulationFigure(*in.lift, sessions,
                                                 "Delaunay triangulation of the " +
                                                     MethodTitle(in.lift->embedding) + " planning space");
                    }});
  } else {
    missing.push_back("the triangulation (lift)");
  }

  // Figs. 3 and 7: the regions.
  if (in.regions != nullptr) {
    const nlohmann::json& inv = in.regions->invariants;
    jobs.push_back({"fig7_regions.png",
                    "Figures 3 and 7. The regions of the safe area (" + in.regions->model +
                        " model) for sequential composition in the " + MethodTitle(in.regions->embedding) +
                        " planning space: a colour per region, the goal region in red, exit boundaries "
                        "dark, each region's waypoint (the centre of its exit boundary) as a white "
                        "circle; coverage " + Percent(inv.value("coverage", kNaN)) + ", " +
                        std::to_string(inv.value("violations", 0)) + " invariant violations.",
                    [&] {
                      RegionsFigureData data;
                      data.title = "Regions in the " + MethodTitle(in.regions->embedding) + " planning space (" +
                                   std::to_string(in.regions->count()) + " regions)";
                      data.regions = in.regions;
                      data.safeset = in.safeset;
                      if (in.safeset != nullptr) {
                        const PlanningDemos& d = in.safeset->demos;
                        for (int s = 0; s < d.demos(); ++s) {
                          data.sessions.paths.push_back(
                              d.points.middleRows(d.offsets[s], d.offsets[s + 1] - d.offsets[s]));
                          data.sessions.labels.push_back(s < static_cast<int>(d.session_ids.size())
                                                             ? d.session_ids[s] : "");
                        }
                      } else if (have_embeddings && emb->methods.count(in.regions->embedding)) {
                        data.sessions = PathsIn(emb->methods.at(in.regions->embedding), *traj);
                      }
                      for (const Plan* p : shown) data.plans.push_back({PlanLabel(*p), p->planning});
                      return RegionsFigure(data);
                    }});
  } else {
    missing.push_back("the regions (safeset, regions)");
  }

  // Fig. 8: residual variance.
  if (in.residuals != nullptr) {
    jobs.push_back({"fig8_residual_variance.png",
                    "Figure 8. Residual variance R(d) = 1 - rho^2 against dimensionality for SVD, "
                    "Isomap and ST-Isomap, over every demonstration and per demonstrator group; the "
                    "circled point is each method's elbow.",
                    [&] { return ResidualFigure(*in.residuals); }});
  } else {
    missing.push_back("the residual variance (residual)");
  }

  // The lifted plan per joint.
  if (traj != nullptr && !shown.empty()) {
    jobs.push_back({"lifted_plan.png",
                    "The lifted plan" + std::string(shown.size() > 1 ? "s" : "") +
                        " (black) against the demonstrations, per joint over time: a plan from a "
                        "demonstration's start against that demonstration (in colour; the others grey); "
                        "the shaded bands lie beyond the joint limits.",
                    [&] {
                      LiftedPlanFigureData data;
                      data.channel_names = traj->channel_names;
                      data.channel_units = traj->channel_units;
                      data.lower = traj->lower;
                      data.upper = traj->upper;
                      for (const auto& s : traj->sessions) {
                        const double t0 = s.time_s.size() > 0 ? s.time_s(0) : 0.0;
                        data.demonstrations.push_back({s.id, s.time_s.array() - t0, s.q});
                      }
                      for (const Plan* p : shown) {
                        data.plans.push_back({PlanLabel(*p), p->time_s, p->q});
                        int own = -1;
                        for (std::size_t s = 0; s < traj->sessions.size(); ++s) {
                          if (p->start_kind == "demonstration" && traj->sessions[s].id == p->start_label) {
                            own = static_cast<int>(s);
                          }
                        }
                        data.own_demonstration.push_back(own);
                      }
                      return LiftedPlanFigure(data);
                    }});
  } else if (traj != nullptr) {
    missing.push_back("a lifted plan (no plan succeeded)");
  }

  // The assessment.
  if (in.assessment != nullptr && !in.assessment->demonstrators.empty()) {
    jobs.push_back({"assessment.png",
                    "Skill assessment: each demonstrator's own residual-variance curve (their sessions "
                    "embedded alone with ST-Isomap) and the skill score.",
                    [&] {
                      std::vector<DemonstratorCurve> curves;
                      for (const auto& d : in.assessment->demonstrators) {
                        curves.push_back({d.demonstrator, d.label, d.residual, d.score});
                      }
                      return AssessmentFigure(curves);
                    }});
    jobs.push_back({"assessment_features.png",
                    "Each demonstrator's skill features against their level (the score's features, the "
                    "combined score and, with ordered labels, the supervised model's held-out score).",
                    [&] { return AssessmentFeaturesFigure(AssessmentFeaturesOf(*in.assessment)); }});
  }

  // Render and encode in parallel.
  std::vector<std::future<RenderedFigure>> futures;
  for (const FigureJob& job : jobs) {
    futures.push_back(std::async(std::launch::async, [&job] {
      const cv::Mat image = job.draw();
      return RenderedFigure{job.file, job.caption, image.cols, image.rows, plot::EncodePng(image)};
    }));
  }
  std::map<std::string, RenderedFigure> figures;
  for (std::size_t i = 0; i < futures.size(); ++i) {
    RenderedFigure f = futures[i].get();
    reporter.Progress(0.1 + 0.8 * (i + 1) / futures.size(), "rendered " + f.file);
    figures[f.file] = std::move(f);
  }

  // The page.
  const std::string dataset = traj != nullptr ? traj->dataset_name : "";
  HtmlPage page("demoplan report" + (dataset.empty() ? "" : ": " + dataset));
  page.Raw("<nav><a href=\"#embeddings\">embeddings</a><a href=\"#residual\">residual variance</a>"
           "<a href=\"#planning\">planning space</a><a href=\"#plans\">plans</a>"
           "<a href=\"#assessment\">skill assessment</a><a href=\"#provenance\">parameters and "
           "provenance</a><a href=\"summary.json\">summary.json</a></nav>\n");
  {
    std::vector<std::vector<std::string>> rows;
    for (const auto& p : in.provenance) rows.push_back({p.stage, p.summary});
    page.Table({"stage", "what it did"}, rows, {}, "The run");
  }
  if (!missing.empty()) {
    std::string text = "Not shown, because the run has no ";
    for (std::size_t i = 0; i < missing.size(); ++i) text += (i ? "; " : "") + missing[i];
    page.Note(text + ".");
  }
  auto put = [&](const std::string& file) {
    auto it = figures.find(file);
    if (it != figures.end()) page.Figure(file, it->second.width, it->second.height, it->second.caption);
  };

  page.Heading(2, "Embeddings", "embeddings");
  put("fig5_embeddings.png");
  put("fig4_projection.png");

  page.Heading(2, "Residual variance", "residual");
  if (in.residuals != nullptr) {
    const Residuals& res = *in.residuals;
    std::vector<std::string> header{"method", "R(2), all"};
    for (const auto& g : res.groups) header.push_back("R(2), " + g);
    header.push_back("elbow d");
    header.push_back("pairs");
    std::vector<std::vector<std::string>> rows;
    for (const auto& m : kMethods) {
      auto it = res.methods.find(m);
      if (it == res.methods.end()) continue;
      std::vector<std::string> row{MethodTitle(m), Num(r2(m), 4)};
      for (const auto& g : res.groups) row.push_back(Num(r2(m, g), 4));
      row.push_back(std::to_string(it->second.overall.elbow));
      row.push_back(std::to_string(it->second.overall.pairs) + (it->second.overall.sampled ? " (sampled)" : ""));
      rows.push_back(row);
    }
    std::vector<bool> numeric(header.size(), true);
    numeric[0] = false;
    page.Table(header, rows, numeric, "Residual variance at two dimensions, and the elbow");
  }
  put("fig8_residual_variance.png");

  page.Heading(2, "Planning space", "planning");
  if (!planning.empty()) page.Paragraph("Planning space: the " + MethodTitle(planning) + " embedding.");
  if (in.regions != nullptr) {
    const nlohmann::json& inv = in.regions->invariants;
    page.Table({"regions", "safe cells", "coverage", "unreachable cells", "invariant violations",
                "waypoint policy", "safe-set model"},
               {{std::to_string(in.regions->count()), JsonNum(inv.value("safe_cells", nlohmann::json()), 0),
                 Percent(inv.value("coverage", kNaN)), JsonNum(inv.value("unreachable_cells", nlohmann::json()), 0),
                 JsonNum(inv.value("violations", nlohmann::json()), 0), in.regions->waypoint_policy,
                 in.regions->model}},
               {true, true, true, true, true, false, false}, "Regions");
    if (in.safeset != nullptr && !in.safeset->model_note.empty()) page.Note(in.safeset->model_note);
  }
  put("fig7_regions.png");
  put("fig6_triangulation.png");

  page.Heading(2, "Plans", "plans");
  if (in.plans != nullptr) {
    const nlohmann::json& m = in.plans->metrics;
    auto metric = [&](const char* group, const char* key, int decimals = 3) {
      return JsonNum(m.value(group, nlohmann::json::object()).value(key, nlohmann::json()), decimals);
    };
    page.Table({"attempted", "succeeded", "refused", "failed", "success rate", "policy"},
               {{JsonNum(m.value("attempted", nlohmann::json()), 0), JsonNum(m.value("succeeded", nlohmann::json()), 0),
                 JsonNum(m.value("refused", nlohmann::json()), 0), JsonNum(m.value("failed", nlohmann::json()), 0),
                 Percent(m.value("success_rate", kNaN)), m.value("policy", "")}},
               {true, true, true, true, true, false}, "Plan outcomes");
    const auto starts = [&](const char* kind) {
      const nlohmann::json k = m.value(kind, nlohmann::json::object());
      return JsonNum(k.value("succeeded", nlohmann::json()), 0) + " of " +
             JsonNum(k.value("attempted", nlohmann::json()), 0);
    };
    page.Table({"demonstration starts planned", "random starts planned",
                "length against the own demonstration, median", "max", "largest joint step, plans",
                "demonstrations"},
               {{starts("demonstration_starts"), starts("random_starts"),
                 metric("length_ratio_to_own_demonstration", "median"),
                 metric("length_ratio_to_own_demonstration", "max"), metric("max_joint_step", "plans"),
                 metric("max_joint_step", "demonstrations")}},
               {true, true, true, true, true, true},
               "Plans from demonstration starts against their own demonstration (joint space, after "
               "denoising); steps at the same planning-space spacing");
    page.Table({"", "joint-limit margin, mean", "margin, smallest", "margin (fraction of range), mean",
                "path length, mean"},
               {{"plans", metric("margin", "plans_mean"), metric("margin", "plans_min"),
                 metric("margin_fraction", "plans_mean"), metric("path_length", "plans_mean")},
                {"demonstrations", metric("margin", "demonstrations_mean"), metric("margin", "demonstrations_min"),
                 metric("margin_fraction", "demonstrations_mean"), metric("path_length", "demonstrations_mean")}},
               {false, true, true, true, true},
               m.value("joint_limits", "") == "no joint limits"
                   ? "Plans against the demonstrations (joint-space units; no joint limits)"
                   : "Plans against the demonstrations (joint-space units)");
  }
  put("lifted_plan.png");
  if (in.plans != nullptr && !in.plans->plans.empty()) {
    std::vector<std::vector<std::string>> rows;
    for (const Plan& p : in.plans->plans) {
      rows.push_back({p.start_kind, p.start_label, p.outcome, p.reason, std::to_string(p.samples()),
                      Num(p.margin), Num(p.path_length), Num(p.duration_s, 2)});
    }
    page.Table({"start", "from", "outcome", "reason", "samples", "margin", "length", "duration (s)"}, rows,
               {false, false, false, false, true, true, true, true}, "Every plan");
  }

  page.Heading(2, "Skill assessment", "assessment");
  if (in.assessment != nullptr) {
    WriteAssessmentSection(*in.assessment, page);
  } else {
    page.Note("The run has no skill assessment.");
  }
  put("assessment_features.png");
  put("assessment.png");

  page.Heading(2, "Parameters and provenance", "provenance");
  {
    std::vector<std::vector<std::string>> rows;
    for (const auto& p : in.provenance) {
      rows.push_back({p.stage, p.type + " v" + std::to_string(p.schema_version), p.key,
                      Short(p.header.content_hash), std::to_string(p.header.stage_version),
                      p.header.demoplan_version});
    }
    // No creation times: the page depends on its inputs' content alone, so a
    // re-run that reproduces them reproduces the page byte for byte.
    page.Table({"stage", "artifact", "cache key", "content hash", "stage version", "demoplan"}, rows,
               {false, false, false, false, true, false}, "Input artifacts");
    std::vector<std::vector<std::string>> params;
    std::set<std::string> seen;
    for (const auto& p : in.provenance) {
      for (const auto& [name, value] : p.header.params.items()) {
        if (!seen.insert(name).second) continue;
        params.push_back({name, ParamText(value), p.stage});
      }
    }
    const nlohmann::json own = ReportParams().ToJson(options);
    for (const auto& [name, value] : own.items()) {
      if (seen.insert(name).second) params.push_back({name, ParamText(value), "report"});
    }
    page.Table({"parameter", "value", "stage"}, params, {}, "Parameters of this run");
  }

  Report report;
  report.summary_json = SummaryJson(in);
  for (auto& [file, f] : figures) report.files[file] = std::move(f.png);
  const std::string html = page.Str();
  report.files["index.html"] = std::vector<std::uint8_t>(html.begin(), html.end());
  report.summary = "index.html with " + std::to_string(figures.size()) + " figures";
  if (!missing.empty()) report.summary += " (" + std::to_string(missing.size()) + " parts missing)";
  reporter.Progress(1.0, "report written");
  return report;
}

}  // namespace demoplan
