#include "schemas/embedding.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "schemas/archive.h"

namespace demoplan {

const MethodEmbedding& Embeddings::Method(const std::string& name) const {
  auto it = methods.find(name);
  if (it == methods.end()) {
    throw InputError("embedding", "has no '" + name + "' embedding");
  }
  return it->second;
}

const char* const Embeddings::kDescription =
    "One method's embedding (svd, isomap or stisomap) of the trajectory samples in dmax "
    "dimensions; each method is its own artifact, written by its own stage (embed.svd, "
    "embed.isomap, embed.stisomap).";

template <class Archive>
void Embeddings::Serialize(Archive& ar) {
  MethodEmbedding& e = SingleEntry(ar, methods, "method", "svd, isomap or stisomap");
  ar.Data("coords", e.coords, {"N", "D"},
          "coordinates: principal (svd) or MDS of the geodesic distances (isomap, stisomap)");
  ar.Data("eigenvalues", e.eigenvalues, {"D"},
          "variance along each axis (svd) or top eigenvalues of -J D^2 J / 2");
  ar.Data("point_index", e.point_index, {"N"}, "point -> stacked trajectory row");
  const bool svd = e.mean.size() > 0;
  ar.OptionalData("mean", e.mean, svd, {"C"}, "svd: data mean");
  ar.OptionalData("components", e.components, svd, {"D", "C"}, "svd: principal axes (rows)");
  ar.OptionalData("landmarks", e.landmarks, !e.landmarks.empty(), {"L"},
                  "landmark MDS: the landmark points (indices into point_index)");
  const bool kept = !e.kept_sources.empty();
  ar.OptionalData("kept_sources", e.kept_sources, kept, {"K"},
                  "points whose geodesic distances are kept for the residual stage: the random "
                  "landmarks (landmark MDS) or a seeded sample (exact MDS); indices into point_index");
  ar.OptionalData("kept_partners", e.kept_partners, kept, {"P"},
                  "the points they are kept to: a seeded sample (landmark MDS) or every point "
                  "(exact MDS); indices into point_index");
  ar.OptionalData("kept_distances", e.kept_distances, kept, {"K", "P"},
                  "geodesic distance from each kept source to each kept partner");
  ar.Meta("dmax", dmax, "largest dimension embedded");
  ar.Meta("info", e.info, "exact or landmark, landmark count, eigensolver, sign convention");
  ar.Meta("summary", summary, "one line on what the stage did");
}

SchemaSpec Embeddings::Schema() { return DescribeFields<Embeddings>(); }

Artifact Embeddings::ToArtifact() const {
  if (methods.size() != 1) {
    throw std::logic_error("an embedding artifact holds one method, not " +
                           std::to_string(methods.size()));
  }
  return WriteFields(*this);
}

Embeddings Embeddings::FromArtifact(const Artifact& a) {
  Embeddings result = ReadFields<Embeddings>(a);
  const auto& [m, e] = *result.methods.begin();
  if (a.Has("mean") != a.Has("components")) {
    throw InputError(a.source(), "embedding '" + m + "': mean and components go together");
  }
  if (a.Has("kept_sources") != a.Has("kept_partners") || a.Has("kept_sources") != a.Has("kept_distances")) {
    throw InputError(a.source(),
                     "embedding '" + m + "': kept_sources, kept_partners and kept_distances go together");
  }
  if (a.Has("kept_sources") &&
      (e.kept_distances.rows() != static_cast<Eigen::Index>(e.kept_sources.size()) ||
       e.kept_distances.cols() != static_cast<Eigen::Index>(e.kept_partners.size()))) {
    throw InputError(a.source(), "embedding '" + m + "': kept_distances is not kept_sources x kept_partners");
  }
  if (a.Has("kept_sources") && (e.kept_sources.empty() || e.kept_partners.empty())) {
    throw InputError(a.source(), "embedding '" + m + "': kept_sources and kept_partners may not be empty");
  }
  for (Eigen::Index i = 0; i < e.kept_distances.size(); ++i) {
    const float d = e.kept_distances.data()[i];
    if (!std::isfinite(d) || d < 0) {
      throw InputError(a.source(), "embedding '" + m + "': kept_distances holds " + std::to_string(d) +
                                       " (a distance must be finite and non-negative)");
    }
  }
  const auto points = static_cast<std::int64_t>(e.point_index.size());
  for (const auto* list : {&e.kept_sources, &e.kept_partners}) {
    for (std::int64_t p : *list) {
      if (p < 0 || p >= points) {
        throw InputError(a.source(), "embedding '" + m + "': a kept point " + std::to_string(p) +
                                         " is not a point of the embedding");
      }
    }
  }
  if (static_cast<std::int64_t>(e.point_index.size()) != e.coords.rows()) {
    throw InputError(a.source(), "embedding '" + m + "': point_index and coords disagree");
  }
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
