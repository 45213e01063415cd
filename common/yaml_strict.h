#ifndef DEMOPLAN_COMMON_YAML_STRICT_H_
#define DEMOPLAN_COMMON_YAML_STRICT_H_

// The YAML that demoplan reads (dataset manifests, parameters files) is
// parsed here, more strictly than YAML allows: every mapping key is a plain
// value (not a list or mapping), and no key appears twice in one mapping
// (YAML parsers keep the last one silently, which hides typos in a file
// that sets a parameter twice).

#include <string>

#include <yaml-cpp/yaml.h>

namespace demoplan {

// "file:line:column" of a node, or `file` when the node has no mark.
std::string YamlPlace(const std::string& file, const YAML::Node& node);

// Parses `text` (named `file` in messages). Throws InputError naming the
// place for malformed YAML, a key that is not a plain value, and a key that
// appears twice in a mapping.
YAML::Node ParseYamlStrict(const std::string& text, const std::string& file);

}  // namespace demoplan

#endif  // DEMOPLAN_COMMON_YAML_STRICT_H_
