#include "schemas/residual.h"

#include "schemas/error.h"
#include "schemas/schema.h"

namespace demoplan {
namespace {

nlohmann::json CurveJson(const ResidualCurve& c) {
  return {{"points", c.points},
          {"pairs", c.pairs},
          {"sampled", c.sampled},
          {"elbow", c.elbow},
          {"standard_error", c.standard_error}};
}

ResidualCurve CurveFrom(const std::vector<double>& r, const nlohmann::json& j) {
  ResidualCurve c;
  c.r = r;
  c.points = j.value("points", std::int64_t{0});
  c.pairs = j.value("pairs", std::int64_t{0});
  c.sampled = j.value("sampled", false);
  c.elbow = j.value("elbow", 0);
  c.standard_error = j.value("standard_error", std::vector<double>(r.size(), 0.0));
  return c;
}

Eigen::VectorXd ToVector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

}  // namespace

Artifact Residuals::ToArtifact() const {
  Artifact a(kType, CurrentSchemaVersion(kType));
  const auto G = static_cast<Eigen::Index>(groups.size());
  if (G > 0) a.PutStrings("groups", groups);
  nlohmann::json overall = nlohmann::json::object();
  nlohmann::json by_group = nlohmann::json::object();
  nlohmann::json elbow = nlohmann::json::object();
  nlohmann::json elbow_by_group = nlohmann::json::object();
  nlohmann::json curves = nlohmann::json::object();
  for (const auto& g : groups) {
    by_group[g] = nlohmann::json::object();
    elbow_by_group[g] = nlohmann::json::object();
  }
  std::vector<std::string> names;
  for (const auto& [m, res] : methods) {
    names.push_back(m);
    if (static_cast<int>(res.overall.r.size()) != dmax) {
      throw std::logic_error("Residuals: method '" + m + "' curve length differs from dmax");
    }
    a.PutVector(m + "/overall", ToVector(res.overall.r));
    a.PutVector(m + "/overall_stderr", ToVector(res.overall.standard_error));
    overall[m] = res.overall.r;
    elbow[m] = res.overall.elbow;
    nlohmann::json group_curves = nlohmann::json::object();
    if (G > 0) {
      Eigen::MatrixXd r(G, dmax), se(G, dmax);
      for (Eigen::Index g = 0; g < G; ++g) {
        const ResidualCurve& c = res.by_group.at(groups[g]);
        r.row(g) = ToVector(c.r).transpose();
        se.row(g) = ToVector(c.standard_error).transpose();
        by_group[groups[g]][m] = c.r;
        elbow_by_group[groups[g]][m] = c.elbow;
        group_curves[groups[g]] = CurveJson(c);
      }
      a.PutMatrix(m + "/by_group", r);
      a.PutMatrix(m + "/by_group_stderr", se);
    }
    curves[m] = {{"overall", CurveJson(res.overall)}, {"groups", group_curves}};
  }
  a.meta()["dmax"] = dmax;
  a.meta()["methods"] = names;
  a.meta()["groups"] = groups;
  a.meta()["residual_variance"] = overall;
  a.meta()["residual_variance_by_group"] = by_group;
  a.meta()["elbow"] = elbow;
  a.meta()["elbow_by_group"] = elbow_by_group;
  a.meta()["curves"] = curves;
  a.meta()["info"] = info;
  a.meta()["summary"] = summary;
  return a;
}

Residuals Residuals::FromArtifact(const Artifact& a) {
  if (a.type() != kType) {
    throw InputError(a.source(), "is a '" + a.type() + "' artifact, expected 'residual'");
  }
  Residuals result;
  result.dmax = a.meta().at("dmax").get<int>();
  result.summary = a.meta().value("summary", "");
  result.info = a.meta().value("info", nlohmann::json::object());
  if (a.Has("groups")) result.groups = a.GetStrings("groups");
  const nlohmann::json& curves = a.meta().at("curves");
  for (const auto& method : a.meta().at("methods")) {
    const std::string m = method.get<std::string>();
    if (!curves.contains(m)) throw InputError(a.source(), "residual '" + m + "' has no curve info");
    MethodResidual res;
    res.overall = CurveFrom(a.GetDoubles(m + "/overall"), curves[m]["overall"]);
    if (!result.groups.empty()) {
      const Eigen::MatrixXd r = a.GetMatrix(m + "/by_group");
      if (r.rows() != static_cast<Eigen::Index>(result.groups.size()) || r.cols() != result.dmax) {
        throw InputError(a.source(), "residual '" + m + "/by_group' has the wrong shape");
      }
      for (std::size_t g = 0; g < result.groups.size(); ++g) {
        std::vector<double> row(r.cols());
        for (Eigen::Index d = 0; d < r.cols(); ++d) row[d] = r(g, d);
        res.by_group[result.groups[g]] =
            CurveFrom(row, curves[m]["groups"].value(result.groups[g], nlohmann::json::object()));
      }
    }
    if (static_cast<int>(res.overall.r.size()) != result.dmax) {
      throw InputError(a.source(), "residual '" + m + "/overall' does not have dmax values");
    }
    result.methods[m] = std::move(res);
  }
  return result;
}

}  // namespace demoplan
