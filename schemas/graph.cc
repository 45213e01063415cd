#include "schemas/graph.h"

#include <stdexcept>

#include "schemas/archive.h"

namespace demoplan {

const char* const Graphs::kDescription =
    "One neighbour graph (isomap: spatial k-NN / epsilon; stisomap: spatio-temporal), written by "
    "its own stage (neighbours.isomap, neighbours.stisomap), as symmetric CSR over V vertices with "
    "E directed entries (each undirected edge twice).";

template <class Archive>
void Graphs::Serialize(Archive& ar) {
  NeighbourGraph& g = SingleEntry(ar, methods, "method", "isomap or stisomap");
  ar.Data("indptr", g.indptr, {"V+1"}, "CSR row pointers");
  ar.Data("indices", g.indices, {"E"}, "CSR column indices");
  ar.Data("weights", g.weights, {"E"}, "edge lengths (stisomap: scaled windowed distances)");
  ar.Data("point_index", g.point_index, {"V"}, "vertex -> stacked trajectory row");
  ar.Data("correspondences", AsRows(g.correspondences), {"*", 2},
          "stisomap: non-trivial spatio-temporal correspondence pairs (vertex ids); isomap: 0 "
          "rows");
  ar.Meta("connectivity", g.connectivity,
          "components found, their sizes, the policy and what it did");
  ar.Meta("summary", summary, "one line on what the stage did");
}

SchemaSpec Graphs::Schema() { return DescribeFields<Graphs>(); }

Artifact Graphs::ToArtifact() const {
  if (methods.size() != 1) {
    throw std::logic_error("a graph artifact holds one graph, not " + std::to_string(methods.size()));
  }
  return WriteFields(*this);
}

Graphs Graphs::FromArtifact(const Artifact& a) {
  Graphs graphs = ReadFields<Graphs>(a);
  const auto& [m, g] = *graphs.methods.begin();
  if (g.indptr.empty() || g.indptr.back() != g.edges() ||
      static_cast<int>(g.point_index.size()) != g.vertices()) {
    throw InputError(a.source(), "graph '" + m + "' is inconsistent (CSR sizes disagree)");
  }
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
