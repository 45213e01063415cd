#include "schemas/report.h"

#include "schemas/archive.h"

namespace demoplan {

namespace {
constexpr const char* kFilePrefix = "files/";
}  // namespace

const char* const Report::kDescription =
    "The report: index.html and its PNG figures as byte arrays, and the content of summary.json.";

template <class Archive>
void Report::Serialize(Archive& ar) {
  ar.Each(kFilePrefix, files, {"bytes"}, "one file of <workdir>/report/, named by its relative path");
  ar.Meta("files", WriteOnly([this] {
            std::vector<std::string> names;
            for (const auto& [path, bytes] : files) names.push_back(path);
            return names;
          }),
          "relative paths of the files, in name order");
  ar.Meta("summary_json", summary_json,
          "summary.json without the stages section (residual_variance, residual_variance_by_group, "
          "elbow, regions, plans, assessment)");
  ar.Meta("summary", summary, "one line on what the stage did");
}

SchemaSpec Report::Schema() { return DescribeFields<Report>(); }

Artifact Report::ToArtifact() const {
  for (const auto& [path, bytes] : files) {
    if (path.empty() || path.front() == '/' || path.find("..") != std::string::npos) {
      throw std::logic_error("report: file path '" + path + "' is not a plain relative path");
    }
  }
  return WriteFields(*this);
}

Report Report::FromArtifact(const Artifact& a) {
  Report r = ReadFields<Report>(a);
  // Every file the meta lists is there (Get names a missing one).
  for (const auto& name : a.meta().at("files")) a.Get(kFilePrefix + name.get<std::string>());
  return r;
}

}  // namespace demoplan
