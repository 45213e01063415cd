#include "schemas/embedding.h"

#include <stdexcept>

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
  if (methods.size() != 1) {
    throw std::logic_error("an embedding artifact holds one method, not " +
                           std::to_string(methods.size()));
  }
  const auto& [m, e] = *methods.begin();
  Artifact a(kType, CurrentSchemaVersion(kType));
  a.PutMatrix("coords", e.coords);
  a.PutVector("eigenvalues", e.eigenvalues);
  a.PutInts("point_index", e.point_index);
  if (e.mean.size() > 0) {
    a.PutVector("mean", e.mean);
    a.PutMatrix("components", e.components);
  }
  if (!e.landmarks.empty()) a.PutInts("landmarks", e.landmarks);
  if (!e.landmark_partners.empty()) {
    a.PutInts("landmark_partners", e.landmark_partners);
    a.PutMatrixF("landmark_distances", e.landmark_distances);
  }
  a.meta()["method"] = m;
  a.meta()["dmax"] = dmax;
  a.meta()["info"] = e.info;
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
  const std::string m = a.meta().at("method").get<std::string>();
  MethodEmbedding e;
  e.coords = a.GetMatrix("coords");
  e.eigenvalues = a.GetVector("eigenvalues");
  e.point_index = a.GetInts("point_index");
  if (a.Has("mean")) {
    e.mean = a.GetVector("mean");
    e.components = a.GetMatrix("components");
  }
  if (a.Has("landmarks")) e.landmarks = a.GetInts("landmarks");
  if (a.Has("landmark_partners")) {
    e.landmark_partners = a.GetInts("landmark_partners");
    e.landmark_distances = a.GetMatrixF("landmark_distances");
    if (e.landmark_distances.rows() != static_cast<Eigen::Index>(e.landmarks.size()) ||
        e.landmark_distances.cols() != static_cast<Eigen::Index>(e.landmark_partners.size())) {
      throw InputError(a.source(), "embedding '" + m + "': landmark_distances is not landmarks x partners");
    }
  }
  if (a.meta().contains("info")) e.info = a.meta()["info"];
  if (static_cast<std::int64_t>(e.point_index.size()) != e.coords.rows()) {
    throw InputError(a.source(), "embedding '" + m + "': point_index and coords disagree");
  }
  result.methods[m] = std::move(e);
  return result;
}

Embeddings Embeddings::FromArtifacts(const std::vector<const Artifact*>& artifacts) {
  Embeddings result;
  for (const Artifact* a : artifacts) {
    Embeddings one = FromArtifact(*a);
    auto& [m, e] = *one.methods.begin();
    if (result.methods.count(m)) {
      throw InputError(a->source(), "a second '" + m + "' embedding");
    }
    if (!result.methods.empty() && one.dmax != result.dmax) {
      throw InputError(a->source(), "embedding '" + m + "' has dmax " + std::to_string(one.dmax) +
                                        ", the others " + std::to_string(result.dmax));
    }
    result.dmax = one.dmax;
    result.summary += (result.summary.empty() ? "" : "; ") + one.summary;
    result.methods[m] = std::move(e);
  }
  return result;
}

}  // namespace demoplan
