#ifndef DEMOPLAN_SCHEMAS_RESIDUAL_H_
#define DEMOPLAN_SCHEMAS_RESIDUAL_H_

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "schemas/artifact.h"

namespace demoplan {

// Residual variance R(d) = 1 - rho^2 for d = 1..dmax over one set of
// points (Tenenbaum, de Silva & Langford 2000).
struct ResidualCurve {
  std::vector<double> r;               // r[d-1] = R(d)
  std::vector<double> standard_error;  // of r[d-1]; 0 when every pair was used
  std::int64_t points = 0;
  std::int64_t pairs = 0;              // pairs the correlation was taken over
  bool sampled = false;                // pairs sampled (seeded) rather than all
  int elbow = 0;                       // intrinsic dimension by the elbow rule
};

// One method's curves: over every embedded point, and over the points of
// each demonstrator group (skill label).
struct MethodResidual {
  ResidualCurve overall;
  std::map<std::string, ResidualCurve> by_group;
};

// The `residual` artifact: "svd", "isomap", "stisomap".
struct Residuals {
  static constexpr const char* kType = "residual";
  static constexpr int kVersion = 1;
  static const char* const kDescription;

  int dmax = 0;
  std::vector<std::string> groups;  // skill labels, sorted
  std::map<std::string, MethodResidual> methods;
  // How it was computed: the elbow rule, the sampling, the seed.
  nlohmann::json info = nlohmann::json::object();
  std::string summary;

  Artifact ToArtifact() const;
  static Residuals FromArtifact(const Artifact& artifact);
  // The field list (schemas/archive.h) and the schema it declares.
  template <class Archive>
  void Serialize(Archive& ar);
  static SchemaSpec Schema();
};

}  // namespace demoplan

#endif  // DEMOPLAN_SCHEMAS_RESIDUAL_H_
