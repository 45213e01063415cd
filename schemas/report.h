#ifndef DEMOPLAN_SCHEMAS_REPORT_H_
#define DEMOPLAN_SCHEMAS_REPORT_H_

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "schemas/artifact.h"

namespace demoplan {

// The `report` artifact: the files of <workdir>/report/ (index.html and the
// figures beside it) and the content of summary.json. The driver writes the
// files out and adds the `stages` section to summary.json.
struct Report {
  static constexpr const char* kType = "report";
  static constexpr int kVersion = 1;
  static const char* const kDescription;

  // Relative path ("index.html", "fig4_projection.png") -> bytes; stored as
  // datasets files/<relative path>.
  std::map<std::string, std::vector<std::uint8_t>> files;
  // residual_variance, residual_variance_by_group, elbow, regions, plans,
  // assessment (docs/design.md §5).
  nlohmann::json summary_json = nlohmann::json::object();
  std::string summary;

  Artifact ToArtifact() const;
  static Report FromArtifact(const Artifact& artifact);
  // The field list (schemas/archive.h) and the schema it declares.
  template <class Archive>
  void Serialize(Archive& ar);
  static SchemaSpec Schema();
};

}  // namespace demoplan

#endif  // DEMOPLAN_SCHEMAS_REPORT_H_
