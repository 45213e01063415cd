#include "schemas/schema.h"

#include <fnmatch.h>

#include <map>
#include <mutex>
#include <regex>
#include <stdexcept>

#include "common/error.h"
#include "schemas/archive.h"
#include "schemas/artifact.h"
#include "schemas/assessment.h"
#include "schemas/embedding.h"
#include "schemas/graph.h"
#include "schemas/liftmap.h"
#include "schemas/plans.h"
#include "schemas/regions.h"
#include "schemas/report.h"
#include "schemas/residual.h"
#include "schemas/safeset.h"
#include "schemas/trajectories.h"

namespace demoplan {

namespace {

using Registry = std::map<std::string, std::map<int, nlohmann::json>>;

const Registry& Schemas() {
  static const Registry registry = [] {
    Registry r;
    for (const SchemaSpec& spec : ArtifactSchemas()) r[spec.type][spec.version] = SchemaJson(spec);
    return r;
  }();
  return registry;
}

std::string VersionList(const std::string& type) {
  std::string list;
  for (int v : SupportedVersions(type)) list += (list.empty() ? "v" : ", v") + std::to_string(v);
  return list.empty() ? "none" : list;
}

std::string ShapeText(const std::vector<std::int64_t>& shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + (shape.size() == 1 ? ",)" : ")");
}

}  // namespace

std::vector<SchemaSpec> ArtifactSchemas() {
  return {Trajectories::Schema(), Graphs::Schema(),  Embeddings::Schema(), Residuals::Schema(),
          LiftMapData::Schema(),  Plans::Schema(),   SafeSet::Schema(),    Regions::Schema(),
          Assessment::Schema(),   Report::Schema()};
}

const nlohmann::json* FindSchema(const std::string& type, int version) {
  const auto& r = Schemas();
  auto t = r.find(type);
  if (t == r.end()) return nullptr;
  auto v = t->second.find(version);
  return v == t->second.end() ? nullptr : &v->second;
}

std::vector<int> SupportedVersions(const std::string& type) {
  std::vector<int> versions;
  const auto& r = Schemas();
  if (auto t = r.find(type); t != r.end()) {
    for (const auto& [v, _] : t->second) versions.push_back(v);
  }
  return versions;
}

std::vector<std::string> SchemaTypes() {
  std::vector<std::string> types;
  for (const auto& [t, _] : Schemas()) types.push_back(t);
  return types;
}

int CurrentSchemaVersion(const std::string& type) {
  const auto versions = SupportedVersions(type);
  if (versions.empty()) throw std::logic_error("no schema for artifact type '" + type + "'");
  return versions.back();
}

void CheckSchemaKnown(const std::string& type, int version, const std::string& where) {
  if (FindSchema(type, version) != nullptr) return;
  if (SupportedVersions(type).empty()) {
    throw InputError(where, "unknown artifact type '" + type + "'");
  }
  throw InputError(where, "is a " + type + " artifact of schema_version " +
                              std::to_string(version) + "; this demoplan (" + DemoplanVersion() +
                              ") reads " + type + " " + VersionList(type) +
                              ". Re-run the stage that made it, or use a matching demoplan.");
}

void ValidateArtifact(const Artifact& artifact, const std::string& where) {
  CheckSchemaKnown(artifact.type(), artifact.schema_version(), where);
  const nlohmann::json& schema = *FindSchema(artifact.type(), artifact.schema_version());
  const std::string label =
      artifact.type() + " v" + std::to_string(artifact.schema_version());
  std::map<std::string, std::int64_t> dims;
  std::map<std::string, const nlohmann::json*> declared;
  static const std::regex kDim(R"(^([A-Za-z_][A-Za-z0-9_]*)([+-][0-9]+)?$)");
  for (const auto& d : schema.at("datasets")) {
    const std::string name = d.at("name");
    declared[name] = &d;
    if (name.find('*') != std::string::npos) continue;
    if (!artifact.Has(name)) {
      if (d.value("optional", false)) continue;
      throw InputError(where, "dataset '" + name + "' is missing (schema " + label + ")");
    }
    const Array& array = artifact.Get(name);
    const std::string dtype = d.at("dtype");
    if (dtype != DTypeName(array.dtype())) {
      throw InputError(where, "dataset '" + name + "' is " + DTypeName(array.dtype()) +
                                  ", schema " + label + " says " + dtype);
    }
    const auto& shape = d.at("shape");
    if (shape.size() != array.shape.size()) {
      throw InputError(where, "dataset '" + name + "' has shape " + ShapeText(array.shape) +
                                  ", schema " + label + " says " + shape.dump() +
                                  " (wrong number of dimensions)");
    }
    for (std::size_t i = 0; i < shape.size(); ++i) {
      const std::int64_t actual = array.shape[i];
      if (shape[i].is_number_integer()) {
        if (actual != shape[i].get<std::int64_t>()) {
          throw InputError(where, "dataset '" + name + "' has shape " + ShapeText(array.shape) +
                                      ", schema " + label + " says " + shape.dump());
        }
        continue;
      }
      const std::string symbol = shape[i];
      if (symbol == "*") continue;
      std::smatch m;
      if (!std::regex_match(symbol, m, kDim)) {
        throw std::logic_error("schema " + label + ": bad dimension '" + symbol + "'");
      }
      const std::int64_t offset = m[2].matched ? std::stoll(m[2].str()) : 0;
      const std::string base = m[1];
      auto [it, inserted] = dims.emplace(base, actual - offset);
      if (!inserted && it->second != actual - offset) {
        throw InputError(where, "dataset '" + name + "' has shape " + ShapeText(array.shape) +
                                    ": dimension " + symbol + " should be " +
                                    std::to_string(it->second + offset) +
                                    " to agree with the other datasets (schema " + label + ")");
      }
    }
  }
  // A declared name with a wildcard ("files/*") admits any dataset it
  // matches, of the declared dtype and rank.
  for (const auto& [name, array] : artifact.arrays()) {
    if (declared.count(name)) continue;
    const nlohmann::json* pattern = nullptr;
    for (const auto& [declared_name, d] : declared) {
      if (declared_name.find('*') != std::string::npos &&
          fnmatch(declared_name.c_str(), name.c_str(), 0) == 0) {
        pattern = d;
      }
    }
    if (pattern != nullptr) {
      if ((*pattern)["dtype"] != DTypeName(array.dtype()) ||
          (*pattern)["shape"].size() != array.shape.size()) {
        throw InputError(where, "dataset '" + name + "' does not match " +
                                    (*pattern)["name"].get<std::string>() + " of schema " + label);
      }
      continue;
    }
    if (!declared.count(name)) {
      throw InputError(where, "dataset '" + name + "' is not part of schema " + label);
    }
  }
  if (schema.contains("meta")) {
    for (const auto& key : schema.at("meta").value("required", nlohmann::json::array())) {
      if (!artifact.meta().contains(key.get<std::string>())) {
        throw InputError(where, "meta key '" + key.get<std::string>() + "' is missing (schema " +
                                    label + ")");
      }
    }
  }
}

}  // namespace demoplan
