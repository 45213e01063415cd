#include "schemas/embedding.h"

#include "schemas/error.h"
#include "schemas/schema.h"

namespace demoplan {

const MethodEmbedding& Embeddings::Method(const std::string& name) const {
  auto it = methods.find(name);
  if (it == methods.end()) {
    throw InputError("embedding", "has no '" + name + "' embedding");
  }
  return it->second;
}

Artifact Embeddings::ToArtifact() const {
  Artifact a(kType, CurrentSchemaVersion(kType));
  nlohmann::json info = nlohmann::json::object();
  std::vector<std::string> names;
  for (const auto& [m, e] : methods) {
    names.push_back(m);
    a.PutMatrix(m + "/coords", e.coords);
    a.PutVector(m + "/eigenvalues", e.eigenvalues);
    a.PutInts(m + "/point_index", e.point_index);
    if (e.mean.size() > 0) {
      a.PutVector(m + "/mean", e.mean);
      a.PutMatrix(m + "/components", e.components);
    }
    if (!e.landmarks.empty()) a.PutInts(m + "/landmarks", e.landmarks);
    if (!e.landmark_partners.empty()) {
      a.PutInts(m + "/landmark_partners", e.landmark_partners);
      a.PutMatrixF(m + "/landmark_distances", e.landmark_distances);
    }
    info[m] = e.info;
  }
  a.meta()["dmax"] = dmax;
  a.meta()["methods"] = names;
  a.meta()["info"] = info;
  a.meta()["summary"] = summary;
  return a;
}

Embeddings Embeddings::FromArtifact(const Artifact& a) {
  if (a.type() != kType) {
    throw InputError(a.source(), "is a '" + a.type() + "' artifact, expected 'embedding'");
  }
  Embeddings result;
  result.dmax = a.meta().at("dmax").get<int>();
  result.summary = a.meta().value("summary", "");
  for (const auto& method : a.meta().at("methods")) {
    const std::string m = method.get<std::string>();
    MethodEmbedding e;
    e.coords = a.GetMatrix(m + "/coords");
    e.eigenvalues = a.GetVector(m + "/eigenvalues");
    e.point_index = a.GetInts(m + "/point_index");
    if (a.Has(m + "/mean")) {
      e.mean = a.GetVector(m + "/mean");
      e.components = a.GetMatrix(m + "/components");
    }
    if (a.Has(m + "/landmarks")) e.landmarks = a.GetInts(m + "/landmarks");
    if (a.Has(m + "/landmark_partners")) {
      e.landmark_partners = a.GetInts(m + "/landmark_partners");
      e.landmark_distances = a.GetMatrixF(m + "/landmark_distances");
      if (e.landmark_distances.rows() != static_cast<Eigen::Index>(e.landmarks.size()) ||
          e.landmark_distances.cols() != static_cast<Eigen::Index>(e.landmark_partners.size())) {
        throw InputError(a.source(), "embedding '" + m + "': landmark_distances is not landmarks x partners");
      }
    }
    if (a.meta().contains("info") && a.meta()["info"].contains(m)) e.info = a.meta()["info"][m];
    if (static_cast<std::int64_t>(e.point_index.size()) != e.coords.rows()) {
      throw InputError(a.source(), "embedding '" + m + "': point_index and coords disagree");
    }
    result.methods[m] = std::move(e);
  }
  return result;
}

}  // namespace demoplan
