#include "schemas/report.h"

#include "schemas/error.h"
#include "schemas/schema.h"

namespace demoplan {

namespace {
constexpr const char* kFilePrefix = "files/";
}  // namespace

Artifact Report::ToArtifact() const {
  Artifact a(kType, CurrentSchemaVersion(kType));
  std::vector<std::string> names;
  for (const auto& [path, bytes] : files) {
    if (path.empty() || path.front() == '/' || path.find("..") != std::string::npos) {
      throw std::logic_error("report: file path '" + path + "' is not a plain relative path");
    }
    names.push_back(path);
    a.PutBytes(kFilePrefix + path, bytes);
  }
  a.meta()["files"] = names;
  a.meta()["summary_json"] = summary_json;
  a.meta()["summary"] = summary;
  return a;
}

Report Report::FromArtifact(const Artifact& a) {
  if (a.type() != kType) {
    throw InputError(a.source(), "is a '" + a.type() + "' artifact, expected 'report'");
  }
  Report r;
  r.summary_json = a.meta().at("summary_json");
  r.summary = a.meta().value("summary", "");
  for (const auto& name : a.meta().at("files")) {
    const std::string path = name.get<std::string>();
    r.files[path] = a.GetBytes(kFilePrefix + path);
  }
  return r;
}

}  // namespace demoplan
