#include "schemas/graph.h"

#include <stdexcept>

#include "schemas/error.h"
#include "schemas/schema.h"

namespace demoplan {

Artifact Graphs::ToArtifact() const {
  if (methods.size() != 1) {
    throw std::logic_error("a graph artifact holds one graph, not " + std::to_string(methods.size()));
  }
  const auto& [method, g] = *methods.begin();
  Artifact a(kType, CurrentSchemaVersion(kType));
  a.PutInts("indptr", g.indptr);
  a.PutInt32s("indices", g.indices);
  a.PutDoubles("weights", g.weights);
  a.PutInts("point_index", g.point_index);
  std::vector<std::int64_t> pairs;
  pairs.reserve(2 * g.correspondences.size());
  for (const auto& p : g.correspondences) pairs.insert(pairs.end(), p.begin(), p.end());
  a.Set("correspondences",
        Array{{static_cast<std::int64_t>(g.correspondences.size()), 2}, std::move(pairs)});
  a.meta()["method"] = method;
  a.meta()["connectivity"] = g.connectivity;
  a.meta()["summary"] = summary;
  return a;
}

Graphs Graphs::FromArtifact(const Artifact& a) {
  if (a.type() != kType) {
    throw InputError(a.source(), "is a '" + a.type() + "' artifact, expected 'graph'");
  }
  Graphs graphs;
  graphs.summary = a.meta().value("summary", "");
  const std::string m = a.meta().at("method").get<std::string>();
  NeighbourGraph g;
  g.indptr = a.GetInts("indptr");
  g.indices = a.GetInt32s("indices");
  g.weights = a.GetDoubles("weights");
  g.point_index = a.GetInts("point_index");
  const auto pairs = a.GetInts("correspondences");
  for (std::size_t i = 0; i + 1 < pairs.size(); i += 2) {
    g.correspondences.push_back({pairs[i], pairs[i + 1]});
  }
  if (a.meta().contains("connectivity")) g.connectivity = a.meta()["connectivity"];
  if (g.indptr.empty() || g.indptr.back() != g.edges() ||
      static_cast<int>(g.point_index.size()) != g.vertices()) {
    throw InputError(a.source(), "graph '" + m + "' is inconsistent (CSR sizes disagree)");
  }
  graphs.methods[m] = std::move(g);
  return graphs;
}

Graphs Graphs::FromArtifacts(const std::vector<const Artifact*>& artifacts) {
  Graphs result;
  for (const Artifact* a : artifacts) {
    Graphs one = FromArtifact(*a);
    auto& [m, g] = *one.methods.begin();
    if (result.methods.count(m)) throw InputError(a->source(), "a second '" + m + "' graph");
    result.summary += (result.summary.empty() ? "" : "; ") + one.summary;
    result.methods[m] = std::move(g);
  }
  return result;
}

}  // namespace demoplan
