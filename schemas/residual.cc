#include "schemas/residual.h"

#include "schemas/archive.h"

namespace demoplan {
namespace {

nlohmann::json CurveJson(const ResidualCurve& c) {
  return {{"points", c.points},
          {"pairs", c.pairs},
          {"sampled", c.sampled},
          {"elbow", c.elbow},
          {"standard_error", c.standard_error}};
}

void ReadCurveJson(const nlohmann::json& j, ResidualCurve& c) {
  c.points = j.value("points", std::int64_t{0});
  c.pairs = j.value("pairs", std::int64_t{0});
  c.sampled = j.value("sampled", false);
  c.elbow = j.value("elbow", 0);
  c.standard_error = j.value("standard_error", std::vector<double>(c.r.size(), 0.0));
}

// Every method a residual artifact may hold, and how its R(d) is measured.
constexpr std::pair<const char*, const char*> kMethods[] = {
    {"svd", "R(d) over every point: reprojected against original Euclidean distances"},
    {"isomap", "R(d) over every point: geodesic against embedding distances"},
    {"stisomap", "R(d) over every point: ST geodesic against embedding distances"}};

// method -> a member of its overall curve.
template <class M>
nlohmann::json PerMethod(const Residuals& r, M ResidualCurve::*member) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [m, res] : r.methods) out[m] = res.overall.*member;
  return out;
}

// group -> method -> a member of the group's curve.
template <class M>
nlohmann::json PerGroupAndMethod(const Residuals& r, M ResidualCurve::*member) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& g : r.groups) {
    out[g] = nlohmann::json::object();
    for (const auto& [m, res] : r.methods) out[g][m] = res.by_group.at(g).*member;
  }
  return out;
}

}  // namespace

const char* const Residuals::kDescription =
    "Residual variance R(d) = 1 - rho^2, d = 1..D, per method (svd, isomap, stisomap), over all "
    "embedded points and per demonstrator group (skill label, G groups).";

template <class Archive>
void Residuals::Serialize(Archive& ar) {
  ar.Meta("dmax", dmax, "largest dimension analysed");
  // Read first: the methods listed are the ones whose datasets are read.
  ar.Meta("methods", Convert(
                         [this] {
                           std::vector<std::string> names;
                           for (const auto& [m, res] : methods) names.push_back(m);
                           return nlohmann::json(names);
                         },
                         [this](const nlohmann::json& names) {
                           for (const auto& m : names) methods[m.get<std::string>()];
                         }),
          "methods present");
  ar.OptionalData("groups", groups, !groups.empty(), {"G"},
                  "the skill labels, sorted; absent when no session has one");
  MethodResidual absent;
  for (const auto& [m, overall] : kMethods) {
    const bool present = methods.count(m) > 0;
    MethodResidual& res = present ? methods.at(m) : absent;
    const std::string name = m;
    // The groups' curves as the rows of a G x dmax matrix.
    const auto by_group = [&](std::vector<double> ResidualCurve::*member) {
      return ConvertData<Eigen::MatrixXd>(
          [this, &res, member] {
            Eigen::MatrixXd rows = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(groups.size()), dmax);
            for (std::size_t g = 0; g < groups.size(); ++g) {
              const std::vector<double>& v = res.by_group.at(groups[g]).*member;
              for (std::size_t d = 0; d < v.size() && d < static_cast<std::size_t>(dmax); ++d) {
                rows(static_cast<Eigen::Index>(g), static_cast<Eigen::Index>(d)) = v[d];
              }
            }
            return rows;
          },
          [this, &res, member](const Eigen::MatrixXd& rows) {
            for (std::size_t g = 0; g < groups.size() && g < static_cast<std::size_t>(rows.rows()); ++g) {
              const Eigen::VectorXd row = rows.row(static_cast<Eigen::Index>(g)).transpose();
              res.by_group[groups[g]].*member = std::vector<double>(row.data(), row.data() + row.size());
            }
          });
    };
    ar.OptionalData(name + "/overall", res.overall.r, present, {"D"}, overall);
    ar.OptionalData(name + "/overall_stderr", res.overall.standard_error, present, {"D"},
                    "standard error of R(d) (0: every pair used)");
    const bool grouped = present && !groups.empty();
    ar.OptionalData(name + "/by_group", by_group(&ResidualCurve::r), grouped, {"G", "D"},
                    "R(d) over the pairs within each group");
    ar.OptionalData(name + "/by_group_stderr", by_group(&ResidualCurve::standard_error), grouped,
                    {"G", "D"}, "standard errors of by_group");
  }
  ar.Meta("groups", WriteOnly([this] { return groups; }), "skill labels (may be empty)");
  // Summaries of the curves, for readers of the meta alone (the report).
  ar.Meta("residual_variance", WriteOnly([this] { return PerMethod(*this, &ResidualCurve::r); }),
          "method -> [R(1), ..., R(dmax)] over every point");
  ar.Meta("residual_variance_by_group",
          WriteOnly([this] { return PerGroupAndMethod(*this, &ResidualCurve::r); }),
          "group -> method -> [R(1), ..., R(dmax)]");
  ar.Meta("elbow", WriteOnly([this] { return PerMethod(*this, &ResidualCurve::elbow); }),
          "method -> intrinsic dimension at the elbow (overall)");
  ar.Meta("elbow_by_group", WriteOnly([this] { return PerGroupAndMethod(*this, &ResidualCurve::elbow); }),
          "group -> method -> elbow");
  ar.Meta("curves", Convert(
                        [this] {
                          nlohmann::json curves = nlohmann::json::object();
                          for (const auto& [m, res] : methods) {
                            nlohmann::json group_curves = nlohmann::json::object();
                            for (const auto& g : groups) group_curves[g] = CurveJson(res.by_group.at(g));
                            curves[m] = {{"overall", CurveJson(res.overall)}, {"groups", group_curves}};
                          }
                          return curves;
                        },
                        [this](const nlohmann::json& curves) {
                          for (auto& [m, res] : methods) {
                            const nlohmann::json c = curves.value(m, nlohmann::json::object());
                            ReadCurveJson(c.value("overall", nlohmann::json::object()), res.overall);
                            const nlohmann::json g = c.value("groups", nlohmann::json::object());
                            for (auto& [group, curve] : res.by_group) {
                              ReadCurveJson(g.value(group, nlohmann::json::object()), curve);
                            }
                          }
                        }),
          "method -> {overall, groups: {group -> ...}}, each {points, pairs, sampled, "
          "standard_error}");
  ar.Meta("info", info, "the elbow rule, the pair sampling and its seed");
  ar.Meta("summary", summary, "one line on what the stage did");
}

SchemaSpec Residuals::Schema() { return DescribeFields<Residuals>(); }

Artifact Residuals::ToArtifact() const {
  for (const auto& [m, res] : methods) {
    if (static_cast<int>(res.overall.r.size()) != dmax) {
      throw std::logic_error("Residuals: method '" + m + "' curve length differs from dmax");
    }
  }
  return WriteFields(*this);
}

Residuals Residuals::FromArtifact(const Artifact& a) {
  Residuals result = ReadFields<Residuals>(a);
  const nlohmann::json& curves = a.meta().at("curves");
  for (const auto& [m, res] : result.methods) {
    if (!curves.contains(m)) throw InputError(a.source(), "residual '" + m + "' has no curve info");
    a.Get(m + "/overall");
    if (!result.groups.empty()) {
      const Array& r = a.Get(m + "/by_group");
      if (r.shape[0] != static_cast<std::int64_t>(result.groups.size()) || r.shape[1] != result.dmax) {
        throw InputError(a.source(), "residual '" + m + "/by_group' has the wrong shape");
      }
    }
    if (static_cast<int>(res.overall.r.size()) != result.dmax) {
      throw InputError(a.source(), "residual '" + m + "/overall' does not have dmax values");
    }
  }
  return result;
}

}  // namespace demoplan
