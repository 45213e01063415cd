#include "common/yaml_strict.h"

#include <map>
#include <vector>

#include "common/error.h"
#include "common/file_io.h"

namespace demoplan {

std::string YamlPlace(const std::string& file, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.is_null() || mark.line < 0 ? file : Place(file, mark.line + 1, mark.column + 1);
}

YAML::Node ParseYamlStrict(const std::string& text, const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw InputError(Place(file, e.mark.line + 1, e.mark.column + 1),
                     "malformed YAML: " + Excerpt(e.msg, 120));
  } catch (const YAML::Exception& e) {
    throw InputError(file, "malformed YAML: " + Excerpt(e.what(), 120));
  }
  // Walked with an explicit stack: the nesting depth is the input's.
  std::vector<YAML::Node> pending = {root};
  while (!pending.empty()) {
    const YAML::Node node = pending.back();
    pending.pop_back();
    if (node.IsSequence()) {
      for (const auto& item : node) pending.push_back(item);
    } else if (node.IsMap()) {
      std::map<std::string, YAML::Node> seen;
      for (const auto& entry : node) {
        if (!entry.first.IsScalar()) {
          throw InputError(YamlPlace(file, entry.first),
                           std::string("a key must be a plain name, not a ") +
                               (entry.first.IsSequence() ? "list"
                                : entry.first.IsMap()    ? "mapping"
                                                         : "null"));
        }
        const std::string& key = entry.first.Scalar();
        const auto [first, inserted] = seen.emplace(key, entry.first);
        if (!inserted) {
          throw InputError(YamlPlace(file, entry.first),
                           "key '" + Excerpt(key) + "' appears twice in one mapping (first at " +
                               YamlPlace(file, first->second) + ")");
        }
        pending.push_back(entry.second);
      }
    }
  }
  return root;
}

}  // namespace demoplan
