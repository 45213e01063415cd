#include "reports/report.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <functional>
#include <optional>
#include <map>
#include <set>

#include "common/error.h"
#include "common/format.h"
#include "reports/figures.h"
#include "reports/html.h"
#include "reports/plot.h"
#include "reports/report_assessment.h"
#include "schemas/archive.h"

namespace demoplan {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string JsonNum(const nlohmann::json& j, int decimals = 3) {
  return j.is_number() ? FixedOrDash(j.get<double>(), decimals) : "-";
}

std::string Percent(double fraction) { return std::isfinite(fraction) ? FixedOrDash(100 * fraction, 1) + " %" : "-"; }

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

std::string Short(const std::string& hash) { return hash.size() > 12 ? hash.substr(0, 12) : hash; }

std::string ParamText(const nlohmann::json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  return v.dump();
}

}  // namespace

bool ReportOptions::Check(std::string* error) const { return ReportParams().Check(*this, error); }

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

namespace {

std::string Count(const nlohmann::json& j) {
  return j.is_number() ? WithThousands(std::llround(j.get<double>())) : "-";
}

// What every figure and table of the report reads.
struct ReportContext {
  const ReportInputs& in;
  const ReportOptions& options;
  std::vector<const Plan*> shown;  // the plans the figures draw
  std::string planning;            // the planning embedding

  bool HaveEmbeddings() const { return in.trajectories != nullptr && in.embeddings != nullptr; }
  bool HasMethod(const std::string& m) const { return HaveEmbeddings() && in.embeddings->methods.count(m) > 0; }
  SessionPaths Paths(const std::string& m) const { return PathsIn(in.embeddings->methods.at(m), *in.trajectories); }
  double R2(const std::string& method, const std::string& group = "") const {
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
  }
};

// A figure to draw: its files' stem and caption; drawing may complete the
// caption with what only the drawing knows (links shown, numbers left out).
struct FigureJob {
  std::string stem;
  std::string caption;
  std::function<plot::Rendered(std::string& caption)> draw;
};

struct RenderedFigure {
  std::string caption;
  plot::Rendered image;
};

std::string PlansPhrase(const ReportContext& c) {
  return c.shown.empty() ? "no planned path" : Counted(static_cast<long long>(c.shown.size()), "planned path", "planned paths");
}

RegionsFigureData RegionsData(const ReportContext& c, bool with_plans) {
  const ReportInputs& in = c.in;
  RegionsFigureData data;
  data.regions = in.regions;
  data.safeset = in.safeset;
  if (in.safeset != nullptr) {
    const PlanningDemos& d = in.safeset->demos;
    for (int s = 0; s < d.demos(); ++s) {
      data.sessions.paths.push_back(d.points.middleRows(d.offsets[s], d.offsets[s + 1] - d.offsets[s]));
      data.sessions.labels.push_back(s < static_cast<int>(d.session_ids.size()) ? d.session_ids[s] : "");
    }
  } else if (c.HasMethod(in.regions->embedding)) {
    data.sessions = c.Paths(in.regions->embedding);
  }
  if (with_plans) {
    for (const Plan* p : c.shown) data.plans.push_back({PlanLabel(*p), p->planning});
  }
  return data;
}

std::string NumbersLeftOut(int left_out) {
  return left_out == 0 ? "" : " " + Counted(left_out, "region number", "region numbers") +
                                  " found no free place and " + (left_out == 1 ? "is" : "are") + " left out.";
}

std::optional<FigureJob> Fig3Regions(const ReportContext& c) {
  if (c.in.regions == nullptr) return std::nullopt;
  const Regions& r = *c.in.regions;
  const nlohmann::json& inv = r.invariants;
  return FigureJob{"fig3_regions",
                   "Figure 3. The regions learned from the demonstrations in the " + MethodTitle(r.embedding) +
                       " planning space: " + Counted(r.count(), "region", "regions") + " (" + r.model +
                       " safe-set model), covering " + Percent(inv.value("coverage", kNaN)) +
                       " of the safe area. Each colour is one region, inside which a straight line reaches its "
                       "exit boundary; the goal region (red) holds the demonstrations' ends. Look whether the "
                       "regions follow the demonstrations' course, and for grey safe cells that no region "
                       "connects to the goal.",
                   [&c](std::string& caption) {
                     RegionsFigureData data = RegionsData(c, false);
                     data.title = "Regions in the " + MethodTitle(c.in.regions->embedding) + " planning space";
                     int left_out = 0;
                     plot::Rendered image = RegionsFigure(data, &left_out);
                     caption += NumbersLeftOut(left_out);
                     return image;
                   }};
}

// The ST-Isomap correspondences as segments in the SVD projection, thinned
// evenly to at most `limit`; `total` receives how many there are.
std::vector<plot::Segment> CorrespondenceLinks(const ReportContext& c, std::size_t* total) {
  std::vector<plot::Segment> links;
  *total = 0;
  if (c.in.graphs == nullptr || !c.in.graphs->methods.count("stisomap")) return links;
  const MethodEmbedding& svd = c.in.embeddings->methods.at("svd");
  const NeighbourGraph& g = c.in.graphs->methods.at("stisomap");
  std::map<std::int64_t, Eigen::Index> svd_row;
  for (Eigen::Index p = 0; p < static_cast<Eigen::Index>(svd.point_index.size()); ++p) svd_row[svd.point_index[p]] = p;
  *total = g.correspondences.size();
  const std::size_t limit = static_cast<std::size_t>(c.options.links_shown);
  const double stride = *total > limit && limit > 0 ? static_cast<double>(*total) / limit : 1.0;
  auto row = [&](std::int64_t v) -> std::int64_t {
    return v >= 0 && v < static_cast<std::int64_t>(g.point_index.size()) ? g.point_index[v] : -1;
  };
  for (double k = 0; limit > 0 && k < static_cast<double>(*total); k += stride) {
    const auto& pair = g.correspondences[static_cast<std::size_t>(k)];
    auto a = svd_row.find(row(pair[0])), b = svd_row.find(row(pair[1]));
    if (a == svd_row.end() || b == svd_row.end()) continue;
    links.push_back({svd.coords(a->second, 0), svd.coords(a->second, 1), svd.coords(b->second, 0),
                     svd.coords(b->second, 1)});
  }
  return links;
}

std::optional<FigureJob> Fig4Projection(const ReportContext& c) {
  if (!c.HasMethod("svd")) return std::nullopt;
  return FigureJob{"fig4_projection",
                   "Figure 4. The 2-D SVD projection of the demonstrations (a colour per session; circles "
                   "mark starts, squares ends), ST-Isomap's correspondences as thin light-red links, and " +
                       PlansPhrase(c) +
                       " (lifted to joint space, then projected; a colour and marker each). Look where "
                       "different parts of the task overlap: the links join samples of different "
                       "demonstrations that ST-Isomap treats as the same moment of the task.",
                   [&c](std::string& caption) {
                     ProjectionFigureData data;
                     data.title = "SVD projection with ST-Isomap correspondences and planned paths";
                     data.sessions = c.Paths("svd");
                     std::size_t total = 0;
                     data.links = CorrespondenceLinks(c, &total);
                     if (total > 0) {
                       caption += " " + WithThousands(static_cast<long long>(data.links.size())) + " of " +
                                  WithThousands(static_cast<long long>(total)) + " correspondences are drawn.";
                     }
                     for (const Plan* p : c.shown) {
                       data.plans.push_back({PlanLabel(*p), ProjectSvd(c.in.embeddings->methods.at("svd"), p->q)});
                     }
                     return ProjectionFigure(data);
                   }};
}

std::optional<FigureJob> Fig5Embeddings(const ReportContext& c) {
  if (!c.HaveEmbeddings()) return std::nullopt;
  return FigureJob{"fig5_embeddings",
                   "Figure 5. The two-dimensional embeddings of the demonstrations by SVD, Isomap and "
                   "ST-Isomap, a colour per session (the same in every figure); circles mark starts, squares "
                   "ends, and each title gives the embedding's residual variance R(2). Look whether the "
                   "sessions follow similar courses without different parts of the task overlapping, and "
                   "whether the starts and the ends group together: that is the space to plan in.",
                   [&c](std::string&) {
                     std::vector<EmbeddingPanel> panels;
                     for (const auto& m : kMethods) {
                       if (!c.HasMethod(m)) continue;
                       const double r = c.R2(m);
                       panels.push_back({MethodTitle(m) + (std::isfinite(r) ? "  (R(2) = " + FixedOrDash(r) + ")" : ""), c.Paths(m)});
                     }
                     return EmbeddingsFigure(panels, SessionLabels(*c.in.trajectories));
                   }};
}

std::optional<FigureJob> Fig6Triangulation(const ReportContext& c) {
  if (c.in.lift == nullptr) return std::nullopt;
  const LiftMapData& lift = *c.in.lift;
  return FigureJob{"fig6_triangulation",
                   "Figure 6. The Delaunay triangulation of the " + WithThousands(lift.vertices()) +
                       " planning-space vertices (" + WithThousands(lift.points()) + " demonstration points) in the " +
                       MethodTitle(lift.embedding) +
                       " embedding. A planned point is lifted to joint space by the barycentric weights of its "
                       "triangle; only points inside the triangulation can be lifted. Look for long, thin "
                       "triangles: they join samples that may lie far apart in joint space.",
                   [&c](std::string&) {
                     const LiftMapData& l = *c.in.lift;
                     SessionPaths sessions;
                     if (c.HasMethod(l.embedding)) sessions = c.Paths(l.embedding);
                     return TriangulationFigure(l, sessions, "Delaunay triangulation of the " + MethodTitle(l.embedding) +
                                                                 " planning space");
                   }};
}

std::optional<FigureJob> Fig7RegionsAndPlans(const ReportContext& c) {
  if (c.in.regions == nullptr) return std::nullopt;
  const Regions& r = *c.in.regions;
  return FigureJob{"fig7_regions_plans",
                   "Figure 7. The regions of figure 3 with " + PlansPhrase(c) +
                       " (a colour and marker each), the exit boundaries dark and each exit boundary's centre "
                       "as a white circle. Within a region a plan heads for a waypoint on the exit boundary "
                       "chosen by the waypoint rule \u201c" + r.waypoint_policy + "\u201d: " +
                       WaypointPolicyText(r.waypoint_policy) +
                       ". Look whether each path passes region by region to the goal and stays inside the "
                       "safe area; " + std::to_string(r.invariants.value("violations", 0)) +
                       " invariant violations.",
                   [&c](std::string& caption) {
                     RegionsFigureData data = RegionsData(c, true);
                     data.title = "Regions and planned paths (" + Counted(c.in.regions->count(), "region", "regions") + ")";
                     int left_out = 0;
                     plot::Rendered image = RegionsFigure(data, &left_out);
                     caption += NumbersLeftOut(left_out);
                     return image;
                   }};
}

std::optional<FigureJob> Fig8Residual(const ReportContext& c) {
  if (c.in.residuals == nullptr) return std::nullopt;
  return FigureJob{"fig8_residual_variance",
                   "Figure 8. Residual variance R(d) = 1 \u2212 \u03c1\u00b2 against dimensionality for SVD, Isomap and "
                   "ST-Isomap, over every demonstration and per demonstrator group. Bars are \u00b12 standard "
                   "errors (summary.json's residual_variance_stderr); the circled point is each method's elbow. "
                   "Look for the elbow (the intrinsic dimension) and for the method that reaches a low R(d) "
                   "first; a group that keeps more variance demonstrated less consistently.",
                   [&c](std::string&) { return ResidualFigure(*c.in.residuals); }};
}

std::optional<FigureJob> LiftedPlanFig(const ReportContext& c) {
  const Trajectories* traj = c.in.trajectories;
  if (traj == nullptr || c.shown.empty()) return std::nullopt;
  return FigureJob{"lifted_plan",
                   "The " + PlansPhrase(c) +
                       " lifted to joint space, per joint over time, each in its own colour (as in figures 4 "
                       "and 7) against the demonstration it starts from (in that session's colour; the other "
                       "demonstrations grey). Shaded bands lie beyond the joint limits. Look whether a plan "
                       "follows its demonstration's shape and stays clear of the limits.",
                   [&c](std::string&) {
                     const Trajectories& t = *c.in.trajectories;
                     LiftedPlanFigureData data;
                     data.channel_names = t.channel_names;
                     data.channel_units = t.channel_units;
                     data.lower = t.lower;
                     data.upper = t.upper;
                     for (const auto& s : t.sessions) {
                       const double t0 = s.time_s.size() > 0 ? s.time_s(0) : 0.0;
                       data.demonstrations.push_back({s.id, s.time_s.array() - t0, s.q});
                     }
                     for (const Plan* p : c.shown) {
                       data.plans.push_back({PlanLabel(*p), p->time_s, p->q});
                       int own = -1;
                       for (std::size_t s = 0; s < t.sessions.size(); ++s) {
                         if (p->start_kind == "demonstration" && t.sessions[s].id == p->start_label) own = static_cast<int>(s);
                       }
                       data.own_demonstration.push_back(own);
                     }
                     return LiftedPlanFigure(data);
                   }};
}

std::optional<FigureJob> AssessmentFig(const ReportContext& c) {
  if (c.in.assessment == nullptr || c.in.assessment->demonstrators.empty()) return std::nullopt;
  return FigureJob{"assessment",
                   "Skill assessment: each demonstrator's own residual-variance curve (their sessions embedded "
                   "alone with ST-Isomap) and the skill score. Look whether the curves of the more skilled "
                   "fall lower, as the paper's figure 8 suggests.",
                   [&c](std::string&) {
                     std::vector<DemonstratorCurve> curves;
                     for (const auto& d : c.in.assessment->demonstrators) curves.push_back({d.demonstrator, d.label, d.residual, d.score});
                     return AssessmentFigure(curves);
                   }};
}

std::optional<FigureJob> AssessmentFeaturesFig(const ReportContext& c) {
  if (c.in.assessment == nullptr || c.in.assessment->demonstrators.empty()) return std::nullopt;
  return FigureJob{"assessment_features",
                   "Each demonstrator's skill features against their level (the score's features, the combined "
                   "score and, with ordered labels, the supervised model's held-out score). Look for features "
                   "whose values separate the levels.",
                   [&c](std::string&) { return AssessmentFeaturesFigure(AssessmentFeaturesOf(*c.in.assessment)); }};
}

// The figures in the paper's order (3 to 8), then the report's own; what
// the page says when a run cannot draw one ("": nothing).
struct FigureDef {
  std::optional<FigureJob> (*make)(const ReportContext&);
  const char* missing;
};
const FigureDef kFigures[] = {
    {Fig3Regions, "the regions (safeset, regions)"},
    {Fig4Projection, ""},
    {Fig5Embeddings, "the embeddings (denoise, embed.svd, embed.isomap, embed.stisomap)"},
    {Fig6Triangulation, "the triangulation (lift)"},
    {Fig7RegionsAndPlans, ""},
    {Fig8Residual, "the residual variance (residual)"},
    {LiftedPlanFig, ""},
    {AssessmentFig, ""},
    {AssessmentFeaturesFig, ""},
};

// --- the page's sections ----------------------------------------------------

class ReportPage {
 public:
  ReportPage(const ReportContext& c, std::map<std::string, RenderedFigure> figures, std::vector<std::string> missing)
      : c_(c), figures_(std::move(figures)), missing_(std::move(missing)),
        page_("demoplan report" + (Dataset().empty() ? "" : ": " + Dataset())) {}

  std::string Write() {
    Header();
    Heading("Regions (figure 3)", "regions");
    Put("fig3_regions");
    Heading("Embeddings (figures 4 and 5)", "embeddings");
    Put("fig4_projection");
    Put("fig5_embeddings");
    Heading("Lifting (figure 6)", "lifting");
    Put("fig6_triangulation");
    Heading("Planning space (figure 7)", "planning");
    RegionsTable();
    Put("fig7_regions_plans");
    Heading("Residual variance (figure 8)", "residual");
    ResidualTable();
    Put("fig8_residual_variance");
    Heading("Plans", "plans");
    PlanTables();
    Put("lifted_plan");
    EveryPlanTable();
    Heading("Skill assessment", "assessment");
    if (c_.in.assessment != nullptr) {
      WriteAssessmentSection(*c_.in.assessment, page_);
    } else {
      page_.Note("The run has no skill assessment.");
    }
    Put("assessment_features");
    Put("assessment");
    Heading("Parameters and provenance", "provenance");
    Provenance();
    return page_.Str();
  }

 private:
  std::string Dataset() const { return c_.in.trajectories != nullptr ? c_.in.trajectories->dataset_name : ""; }
  void Heading(const std::string& text, const std::string& id) { page_.Heading(2, text, id); }
  void Put(const std::string& stem) {
    auto it = figures_.find(stem);
    if (it == figures_.end()) return;
    page_.Figure(stem + ".png", it->second.image.width, it->second.image.height, it->second.caption, stem + ".svg");
  }
  void Header();
  void RegionsTable();
  void ResidualTable();
  void PlanTables();
  void EveryPlanTable();
  void Provenance();
  void ParameterTable();

  const ReportContext& c_;
  std::map<std::string, RenderedFigure> figures_;
  std::vector<std::string> missing_;
  HtmlPage page_;
};

void ReportPage::Header() {
  page_.Raw("<nav><a href=\"#regions\">regions</a><a href=\"#embeddings\">embeddings</a><a href=\"#lifting\">"
            "lifting</a><a href=\"#planning\">planning space</a><a href=\"#residual\">residual variance</a>"
            "<a href=\"#plans\">plans</a><a href=\"#assessment\">skill assessment</a><a href=\"#provenance\">"
            "parameters and provenance</a><a href=\"summary.json\">summary.json</a></nav>\n");
  std::vector<std::vector<std::string>> rows;
  for (const auto& p : c_.in.provenance) rows.push_back({p.stage, p.summary});
  page_.Table({"stage", "what it did"}, rows, {}, "The run");
  if (!missing_.empty()) {
    std::string text = "Not shown, because the run has no ";
    for (std::size_t i = 0; i < missing_.size(); ++i) text += (i ? "; " : "") + missing_[i];
    page_.Note(text + ".");
  }
  if (!c_.planning.empty()) page_.Paragraph("Planning space: the " + MethodTitle(c_.planning) + " embedding.");
}

void ReportPage::RegionsTable() {
  if (c_.in.regions == nullptr) return;
  const Regions& r = *c_.in.regions;
  const nlohmann::json& inv = r.invariants;
  page_.Table({"regions", "safe cells", "coverage", "unreachable cells", "invariant violations", "waypoint policy",
               "safe-set model"},
              {{WithThousands(r.count()), Count(inv.value("safe_cells", nlohmann::json())),
                Percent(inv.value("coverage", kNaN)), Count(inv.value("unreachable_cells", nlohmann::json())),
                Count(inv.value("violations", nlohmann::json())), r.waypoint_policy, r.model}},
              {true, true, true, true, true, false, false}, "Regions");
  if (c_.in.safeset != nullptr && !c_.in.safeset->model_note.empty()) page_.Note(c_.in.safeset->model_note);
}

void ReportPage::ResidualTable() {
  if (c_.in.residuals == nullptr) return;
  const Residuals& res = *c_.in.residuals;
  std::vector<std::string> header{"method", "R(2), all", "\u00b1 standard error"};
  for (const auto& g : res.groups) header.push_back("R(2), " + g);
  header.push_back("elbow d");
  header.push_back("pairs");
  std::vector<std::vector<std::string>> rows;
  for (const auto& m : kMethods) {
    auto it = res.methods.find(m);
    if (it == res.methods.end()) continue;
    const ResidualCurve& overall = it->second.overall;
    const double se = overall.standard_error.size() >= 2 ? overall.standard_error[1] : kNaN;
    std::vector<std::string> row{MethodTitle(m), FixedOrDash(c_.R2(m), 4), se > 0 ? FixedOrDash(se, 4) : "exact"};
    for (const auto& g : res.groups) row.push_back(FixedOrDash(c_.R2(m, g), 4));
    row.push_back(std::to_string(overall.elbow));
    row.push_back(WithThousands(overall.pairs) + (overall.sampled ? " (sampled)" : ""));
    rows.push_back(row);
  }
  std::vector<bool> numeric(header.size(), true);
  numeric[0] = false;
  page_.Table(header, rows, numeric, "Residual variance at two dimensions, and the elbow");
}

void ReportPage::PlanTables() {
  if (c_.in.plans == nullptr) return;
  const nlohmann::json& m = c_.in.plans->metrics;
  auto metric = [&](const char* group, const char* key, int decimals = 3) {
    return JsonNum(m.value(group, nlohmann::json::object()).value(key, nlohmann::json()), decimals);
  };
  page_.Table({"attempted", "succeeded", "refused", "failed", "success rate", "policy"},
              {{Count(m.value("attempted", nlohmann::json())), Count(m.value("succeeded", nlohmann::json())),
                Count(m.value("refused", nlohmann::json())), Count(m.value("failed", nlohmann::json())),
                Percent(m.value("success_rate", kNaN)), m.value("policy", "")}},
              {true, true, true, true, true, false}, "Plan outcomes");
  const auto starts = [&](const char* kind) {
    const nlohmann::json k = m.value(kind, nlohmann::json::object());
    return Count(k.value("succeeded", nlohmann::json())) + " of " + Count(k.value("attempted", nlohmann::json()));
  };
  page_.Table({"demonstration starts planned", "random starts planned", "length against the own demonstration, median",
               "max", "largest joint step, plans", "demonstrations"},
              {{starts("demonstration_starts"), starts("random_starts"),
                metric("length_ratio_to_own_demonstration", "median"), metric("length_ratio_to_own_demonstration", "max"),
                metric("max_joint_step", "plans"), metric("max_joint_step", "demonstrations")}},
              {true, true, true, true, true, true},
              "Plans from demonstration starts against their own demonstration (joint space, after denoising); "
              "steps at the same planning-space spacing");
  page_.Table({"", "joint-limit margin, mean", "margin, smallest", "margin (fraction of range), mean", "path length, mean"},
              {{"plans", metric("margin", "plans_mean"), metric("margin", "plans_min"), metric("margin_fraction", "plans_mean"),
                metric("path_length", "plans_mean")},
               {"demonstrations", metric("margin", "demonstrations_mean"), metric("margin", "demonstrations_min"),
                metric("margin_fraction", "demonstrations_mean"), metric("path_length", "demonstrations_mean")}},
              {false, true, true, true, true},
              m.value("joint_limits", "") == "no joint limits"
                  ? "Plans against the demonstrations (joint-space units; no joint limits)"
                  : "Plans against the demonstrations (joint-space units)");
}

void ReportPage::EveryPlanTable() {
  if (c_.in.plans == nullptr || c_.in.plans->plans.empty()) return;
  std::vector<std::vector<std::string>> rows;
  for (const Plan& p : c_.in.plans->plans) {
    rows.push_back({p.start_kind, p.start_label, p.outcome, p.reason, WithThousands(p.samples()), FixedOrDash(p.margin),
                    FixedOrDash(p.path_length), FixedOrDash(p.duration_s, 2)});
  }
  page_.Table({"start", "from", "outcome", "reason", "samples", "margin", "length", "duration (s)"}, rows,
              {false, false, false, false, true, true, true, true}, "Every plan");
}

void ReportPage::Provenance() {
  std::vector<std::vector<std::string>> rows;
  for (const auto& p : c_.in.provenance) {
    rows.push_back({p.stage, p.type + " v" + std::to_string(p.schema_version), p.key, Short(p.header.content_hash),
                    std::to_string(p.header.stage_version), p.header.demoplan_version});
  }
  // No creation times, run id or --set origin here: the artifact depends on
  // its inputs' content alone (the export adds the run's own facts).
  page_.Table({"stage", "artifact", "cache key", "content hash", "stage version", "demoplan"}, rows,
              {false, false, false, false, true, false}, "Input artifacts");
  ParameterTable();
}

// Every parameter with its value and whether it differs from the default.
// The origin cell names its parameter, so that the export can mark the
// ones given with --set.
void ReportPage::ParameterTable() {
  std::vector<std::array<std::string, 3>> params;  // name, value json, stage
  std::map<std::string, nlohmann::json> values;
  for (const auto& p : c_.in.provenance) {
    for (const auto& [name, value] : p.header.params.items()) {
      if (values.emplace(name, value).second) params.push_back({name, "", p.stage});
    }
  }
  const nlohmann::json own = ReportParams().ToJson(c_.options);
  for (const auto& [name, value] : own.items()) {
    if (values.emplace(name, value).second) params.push_back({name, "", "report"});
  }
  int changed = 0;
  std::string html = "<table class=\"params\">\n<caption>Parameters of this run</caption>\n"
                     "<tr><th>parameter</th><th>value</th><th>stage</th><th>default</th><th>origin</th></tr>\n";
  for (const auto& [name, unused, stage] : params) {
    const nlohmann::json& value = values.at(name);
    const nlohmann::json def = c_.in.param_defaults.value(name, nlohmann::json());
    const bool differs = !def.is_null() && def != value;
    changed += differs;
    html += std::string("<tr") + (differs ? " class=\"changed\"" : "") + "><td>" + HtmlEscape(name) + "</td><td>" +
            HtmlEscape(ParamText(value)) + "</td><td>" + HtmlEscape(stage) + "</td><td>" +
            (def.is_null() ? "-" : HtmlEscape(ParamText(def))) + "</td><td data-param=\"" + HtmlEscape(name) + "\">" +
            (differs ? "<strong>changed</strong>" : def.is_null() ? "" : "default") + "</td></tr>\n";
  }
  html += "</table>\n";
  page_.Raw(html);
  page_.Note(Counted(changed, "parameter differs", "parameters differ") + " from the default (bold rows).");
}

}  // namespace

Report RunReport(const ReportInputs& in, const ReportOptions& options, Reporter& reporter) {
  reporter.Progress(0.0, "preparing figures");
  ReportContext context{in, options, ShownPlans(in.plans, options.plans_shown),
                        in.lift != nullptr ? in.lift->embedding : in.regions != nullptr ? in.regions->embedding : ""};
  std::vector<FigureJob> jobs;
  std::vector<std::string> missing;
  for (const FigureDef& def : kFigures) {
    if (auto job = def.make(context)) {
      jobs.push_back(std::move(*job));
    } else if (*def.missing != '\0') {
      missing.push_back(def.missing);
    }
  }
  if (in.trajectories != nullptr && context.shown.empty()) missing.push_back("a lifted plan (no plan succeeded)");

  // One at a time: PLplot draws into one global stream.
  std::map<std::string, RenderedFigure> figures;
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    RenderedFigure f{jobs[i].caption, {}};
    f.image = jobs[i].draw(f.caption);
    figures.emplace(jobs[i].stem, std::move(f));
    reporter.Progress(0.05 + 0.85 * (i + 1) / jobs.size(), "drew " + jobs[i].stem);
  }

  Report report;
  report.summary_json = SummaryJson(in);
  for (const auto& [stem, f] : figures) {
    report.files[stem + ".png"] = f.image.png;
    report.files[stem + ".svg"] = std::vector<std::uint8_t>(f.image.svg.begin(), f.image.svg.end());
  }
  const std::string html = ReportPage(context, std::move(figures), missing).Write();
  report.files["index.html"] = std::vector<std::uint8_t>(html.begin(), html.end());
  report.summary = "index.html with " + Counted(static_cast<long long>(jobs.size()), "figure", "figures") + " (PNG and SVG)";
  if (!missing.empty()) report.summary += " (" + std::to_string(missing.size()) + " parts missing)";
  reporter.Progress(1.0, "report written");
  return report;
}

}  // namespace demoplan
