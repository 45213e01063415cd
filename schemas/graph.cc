#include "schemas/graph.h"

#include "schemas/error.h"
#include "schemas/schema.h"

namespace demoplan {

Artifact Graphs::ToArtifact() const {
  Artifact a(kType, CurrentSchemaVersion(kType));
  nlohmann::json connectivity = nlohmann::json::object();
  for (const auto& [method, g] : methods) {
    a.PutInts(method + "/indptr", g.indptr);
    a.PutInt32s(method + "/indices", g.indices);
    a.PutDoubles(method + "/weights", g.weights);
    a.PutInts(method + "/point_index", g.point_index);
    std::vector<std::int64_t> pairs;
    pairs.reserve(2 * g.correspondences.size());
    for (const auto& p : g.correspondences) pairs.insert(pairs.end(), p.begin(), p.end());
    a.Set(method + "/correspondences",
          Array{{static_cast<std::int64_t>(g.correspondences.size()), 2}, std::move(pairs)});
    connectivity[method] = g.connectivity;
  }
  std::vector<std::string> names;
  for (const auto& [method, _] : methods) names.push_back(method);
  a.meta()["methods"] = names;
  a.meta()["connectivity"] = connectivity;
  a.meta()["summary"] = summary;
  return a;
}

Graphs Graphs::FromArtifact(const Artifact& a) {
  if (a.type() != kType) {
    throw InputError(a.source(), "is a '" + a.type() + "' artifact, expected 'graph'");
  }
  Graphs graphs;
  graphs.summary = a.meta().value("summary", "");
  for (const auto& method : a.meta().at("methods")) {
    const std::string m = method.get<std::string>();
    NeighbourGraph g;
    g.indptr = a.GetInts(m + "/indptr");
    g.indices = a.GetInt32s(m + "/indices");
    g.weights = a.GetDoubles(m + "/weights");
    g.point_index = a.GetInts(m + "/point_index");
    const auto pairs = a.GetInts(m + "/correspondences");
    for (std::size_t i = 0; i + 1 < pairs.size(); i += 2) {
      g.correspondences.push_back({pairs[i], pairs[i + 1]});
    }
    if (a.meta().contains("connectivity") && a.meta()["connectivity"].contains(m)) {
      g.connectivity = a.meta()["connectivity"][m];
    }
    if (g.indptr.empty() || g.indptr.back() != g.edges() ||
        static_cast<int>(g.point_index.size()) != g.vertices()) {
      throw InputError(a.source(), "graph '" + m + "' is inconsistent (CSR sizes disagree)");
    }
    graphs.methods[m] = std::move(g);
  }
  return graphs;
}

}  // namespace demoplan
