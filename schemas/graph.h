#ifndef DEMOPLAN_SCHEMAS_GRAPH_H_
#define DEMOPLAN_SCHEMAS_GRAPH_H_

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "schemas/artifact.h"

namespace demoplan {

// An undirected weighted graph over (a subset of) the stacked trajectory
// samples, as symmetric CSR: the neighbours of vertex i are
// indices[indptr[i] .. indptr[i+1]) with edge lengths weights[...].
struct NeighbourGraph {
  std::vector<std::int64_t> indptr;
  std::vector<std::int32_t> indices;
  std::vector<double> weights;
  // Graph vertex -> row of the stacked trajectories. The identity unless the
  // connectivity policy dropped points.
  std::vector<std::int64_t> point_index;
  // ST-Isomap: the non-trivial spatio-temporal correspondences (pairs of
  // graph vertices), for the report. Empty for other methods.
  std::vector<std::array<std::int64_t, 2>> correspondences;
  // What the connectivity step found and did.
  nlohmann::json connectivity = nlohmann::json::object();

  int vertices() const { return static_cast<int>(indptr.empty() ? 0 : indptr.size() - 1); }
  std::int64_t edges() const { return static_cast<std::int64_t>(indices.size()); }
};

// Neighbour graphs by the embedding method that needs them ("isomap",
// "stisomap"). The `graph` artifact holds one, so that each graph is its own
// stage and a parameter only one graph reads re-runs only that graph.
struct Graphs {
  static constexpr const char* kType = "graph";
  static constexpr int kVersion = 2;
  static const char* const kDescription;

  std::map<std::string, NeighbourGraph> methods;
  std::string summary;

  // The artifact of the one graph held; a logic error for any other count.
  Artifact ToArtifact() const;
  // One `graph` artifact: a single method's graph.
  static Graphs FromArtifact(const Artifact& artifact);
  // The field list (schemas/archive.h) and the schema it declares.
  template <class Archive>
  void Serialize(Archive& ar);
  static SchemaSpec Schema();
  // Several, one graph each, not repeating a method.
  static Graphs FromArtifacts(const std::vector<const Artifact*>& artifacts);
};

}  // namespace demoplan

#endif  // DEMOPLAN_SCHEMAS_GRAPH_H_
