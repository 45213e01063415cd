#include "schemas/archive.h"

#include "schemas/schema.h"

namespace demoplan {

nlohmann::json SchemaJson(const SchemaSpec& spec) {
  nlohmann::json datasets = nlohmann::json::array();
  for (const DatasetSpec& d : spec.datasets) {
    nlohmann::json shape = nlohmann::json::array();
    for (const Dim& dim : d.shape) shape.push_back(dim.value);
    nlohmann::json entry = {{"name", d.name},
                            {"dtype", DTypeName(d.dtype)},
                            {"shape", shape},
                            {"description", d.description}};
    if (d.optional) entry["optional"] = true;
    datasets.push_back(std::move(entry));
  }
  nlohmann::json required = nlohmann::json::array();
  nlohmann::json described = nlohmann::json::object();
  for (const MetaSpec& m : spec.meta) {
    if (m.required) required.push_back(m.key);
    described[m.key] = m.description;
  }
  return {{"type", spec.type},
          {"version", spec.version},
          {"description", spec.description},
          {"datasets", datasets},
          {"meta", {{"required", required}, {"description", described}}}};
}

std::string SchemaDefsText(const SchemaSpec& spec) {
  const auto quoted = [](const std::string& s) { return nlohmann::json(s).dump(); };
  std::string text = "{\n";
  text += "  \"type\": " + quoted(spec.type) + ",\n";
  text += "  \"version\": " + std::to_string(spec.version) + ",\n";
  text += "  \"description\": " + quoted(spec.description) + ",\n";
  text += "  \"datasets\": [\n";
  for (std::size_t i = 0; i < spec.datasets.size(); ++i) {
    const DatasetSpec& d = spec.datasets[i];
    std::string shape;
    for (const Dim& dim : d.shape) shape += (shape.empty() ? "" : ", ") + dim.value.dump();
    text += "    {\"name\": " + quoted(d.name) + ", \"dtype\": " + quoted(DTypeName(d.dtype)) +
            ", \"shape\": [" + shape + "]" + (d.optional ? ", \"optional\": true" : "") +
            ", \"description\": " + quoted(d.description) + "}" +
            (i + 1 < spec.datasets.size() ? ",\n" : "\n");
  }
  text += "  ],\n";
  std::string required, described;
  for (std::size_t i = 0; i < spec.meta.size(); ++i) {
    const MetaSpec& m = spec.meta[i];
    if (m.required) required += (required.empty() ? "" : ", ") + quoted(m.key);
    described += "      " + quoted(m.key) + ": " + quoted(m.description) +
                 (i + 1 < spec.meta.size() ? ",\n" : "\n");
  }
  text += "  \"meta\": {\n";
  text += "    \"required\": [" + required + "],\n";
  text += "    \"description\": {\n" + described + "    }\n";
  text += "  }\n}\n";
  return text;
}

ReadArchive::ReadArchive(const Artifact& artifact)
    : artifact_(artifact), where_(artifact.source().empty() ? artifact.type() : artifact.source()) {
  ValidateArtifact(artifact, where_);
}

void ReadArchive::Each(const std::string& prefix,
                       std::map<std::string, std::vector<std::uint8_t>>& map, const Shape&,
                       const char*) {
  for (const auto& [name, array] : artifact_.arrays()) {
    if (name.compare(0, prefix.size(), prefix) == 0) {
      map[name.substr(prefix.size())] = artifact_.GetBytes(name);
    }
  }
}

}  // namespace demoplan
