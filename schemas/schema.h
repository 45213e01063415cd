#ifndef DEMOPLAN_SCHEMAS_SCHEMA_H_
#define DEMOPLAN_SCHEMAS_SCHEMA_H_

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace demoplan {

class Artifact;
struct SchemaSpec;

// Every artifact type's current schema, from its field list (schemas/archive.h).
std::vector<SchemaSpec> ArtifactSchemas();

// The artifact schemas, as declared by each type's field list (its
// Serialize; schemas/defs/<type>.v<version>.json is the same text, kept equal
// by schema_defs_test). Each describes the datasets (name, dtype, shape,
// whether optional) and the meta keys an artifact of that type and version
// holds.
const nlohmann::json* FindSchema(const std::string& type, int version);
std::vector<int> SupportedVersions(const std::string& type);
std::vector<std::string> SchemaTypes();
// The current (newest) version of a type; writers use it.
int CurrentSchemaVersion(const std::string& type);

// Throws InputError naming `where` when the type or version is unknown
// ("... has schema_version 3; this demoplan reads trajectories v1").
void CheckSchemaKnown(const std::string& type, int version, const std::string& where);

// Checks every dataset against the schema: required ones present, no unknown
// ones, dtypes, shapes (named dimensions must agree across datasets), and the
// required meta keys. Throws InputError naming `where`.
void ValidateArtifact(const Artifact& artifact, const std::string& where);

}  // namespace demoplan

#endif  // DEMOPLAN_SCHEMAS_SCHEMA_H_
