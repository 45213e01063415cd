#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "schemas/archive.h"
#include "schemas/schema.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;

// schemas/defs/*.json is the published form of every type's field list. It
// is compared with the field lists here, and rewritten from them with
//   DEMOPLAN_WRITE_SCHEMA_DEFS=1 ctest -R schemas/SchemaDefs
const fs::path kDefs = fs::path(DEMOPLAN_SOURCE_DIR) / "schemas" / "defs";

std::string FileName(const SchemaSpec& spec) {
  return spec.type + ".v" + std::to_string(spec.version) + ".json";
}

TEST(SchemaDefs, EveryDefsFileIsTheTextOfItsFieldList) {
  const bool write = std::getenv("DEMOPLAN_WRITE_SCHEMA_DEFS") != nullptr;
  for (const SchemaSpec& spec : ArtifactSchemas()) {
    const fs::path path = kDefs / FileName(spec);
    const std::string expected = SchemaDefsText(spec);
    if (write) {
      std::ofstream(path, std::ios::binary) << expected;
      continue;
    }
    std::ifstream in(path, std::ios::binary);
    ASSERT_TRUE(in) << path << " is missing; write it with DEMOPLAN_WRITE_SCHEMA_DEFS=1";
    std::stringstream text;
    text << in.rdbuf();
    EXPECT_EQ(text.str(), expected) << path << " differs from " << spec.type
                                    << "'s field list; rewrite it with DEMOPLAN_WRITE_SCHEMA_DEFS=1";
    EXPECT_EQ(nlohmann::json::parse(text.str()), SchemaJson(spec)) << path;
  }
}

TEST(SchemaDefs, NoDefsFileWithoutAFieldList) {
  std::set<std::string> declared;
  for (const SchemaSpec& spec : ArtifactSchemas()) declared.insert(FileName(spec));
  for (const auto& entry : fs::directory_iterator(kDefs)) {
    EXPECT_TRUE(declared.count(entry.path().filename().string()))
        << entry.path() << " describes no artifact type of this demoplan";
  }
}

TEST(SchemaDefs, ValidatorSeesTheFieldLists) {
  for (const SchemaSpec& spec : ArtifactSchemas()) {
    const nlohmann::json* schema = FindSchema(spec.type, spec.version);
    ASSERT_NE(schema, nullptr) << spec.type;
    EXPECT_EQ(*schema, SchemaJson(spec));
    EXPECT_EQ(CurrentSchemaVersion(spec.type), spec.version);
  }
}

}  // namespace
}  // namespace demoplan
