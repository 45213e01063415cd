#include "common/params.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>

#include "common/file_io.h"
#include "common/format.h"
#include "common/yaml_strict.h"

namespace demoplan {
namespace {

std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1] ? 1 : 0)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

[[noreturn]] void Reject(const ParamDecl& decl, const nlohmann::json& value,
                         const std::string& where) {
  throw InputError(where, decl.name + " = " + Excerpt(FormatParamValue(value)) + ": expected " +
                              decl.Allowed());
}

}  // namespace

std::string ParamDecl::TypeName() const {
  switch (kind) {
    case ParamKind::kInt: return keywords.empty() ? "int" : "int|word";
    case ParamKind::kDouble: return "float";
    case ParamKind::kBool: return "bool";
    case ParamKind::kString: return "string";
    case ParamKind::kChoice: return "choice";
  }
  return "?";
}

std::string ParamDecl::Allowed() const {
  auto range = [this] {
    if (std::isinf(min) && std::isinf(max)) return std::string();
    return " in [" + Significant(min) + ", " + Significant(max) + "]";
  };
  auto list = [](const std::vector<std::string>& words) {
    std::string s;
    for (const auto& w : words) s += (s.empty() ? "" : ", ") + w;
    return s;
  };
  switch (kind) {
    case ParamKind::kInt:
      return "an integer" + range() + (choices.empty() ? "" : " or one of " + list(choices));
    case ParamKind::kDouble: return "a number" + range();
    case ParamKind::kBool: return "true or false";
    case ParamKind::kString: return "a string";
    case ParamKind::kChoice: return "one of " + list(choices);
  }
  return "?";
}

std::string FormatParamValue(const nlohmann::json& value) {
  if (value.is_string()) return value.get<std::string>();
  return value.dump();
}

nlohmann::json CoerceParam(const ParamDecl& decl, const nlohmann::json& value,
                           const std::string& where) {
  switch (decl.kind) {
    case ParamKind::kInt: {
      if (value.is_string()) {
        const std::string word = value.get<std::string>();
        if (decl.keywords.count(word)) return word;
        return ParseParamText(decl, word, where);
      }
      double x = 0;
      if (value.is_number_integer()) {
        x = static_cast<double>(value.get<std::int64_t>());
      } else if (value.is_number_float() && std::floor(value.get<double>()) == value.get<double>()) {
        x = value.get<double>();
      } else {
        Reject(decl, value, where);
      }
      if (x < decl.min || x > decl.max) Reject(decl, value, where);
      return static_cast<std::int64_t>(x);
    }
    case ParamKind::kDouble: {
      if (value.is_string()) return ParseParamText(decl, value.get<std::string>(), where);
      if (!value.is_number()) Reject(decl, value, where);
      const double x = value.get<double>();
      if (!std::isfinite(x) || x < decl.min || x > decl.max) Reject(decl, value, where);
      return x;
    }
    case ParamKind::kBool:
      if (value.is_boolean()) return value;
      if (value.is_string()) return ParseParamText(decl, value.get<std::string>(), where);
      Reject(decl, value, where);
    case ParamKind::kString:
      if (value.is_string()) return value;
      Reject(decl, value, where);
    case ParamKind::kChoice:
      if (value.is_string() && std::find(decl.choices.begin(), decl.choices.end(),
                                         value.get<std::string>()) != decl.choices.end()) {
        return value;
      }
      if (value.is_string()) {
        const std::string near = DidYouMean(value.get<std::string>(), decl.choices);
        if (!near.empty()) {
          throw InputError(where, decl.name + " = " + Excerpt(FormatParamValue(value)) + ": expected " +
                                      decl.Allowed() + " (did you mean '" + near + "'?)");
        }
      }
      Reject(decl, value, where);
  }
  Reject(decl, value, where);
}

nlohmann::json ParseParamText(const ParamDecl& decl, const std::string& text,
                              const std::string& where) {
  switch (decl.kind) {
    case ParamKind::kInt: {
      if (decl.keywords.count(text)) return text;
      std::size_t used = 0;
      long long x = 0;
      try {
        x = std::stoll(text, &used);
      } catch (...) {
        Reject(decl, text, where);
      }
      if (used != text.size()) Reject(decl, text, where);
      return CoerceParam(decl, static_cast<std::int64_t>(x), where);
    }
    case ParamKind::kDouble: {
      std::size_t used = 0;
      double x = 0;
      try {
        x = std::stod(text, &used);
      } catch (...) {
        Reject(decl, text, where);
      }
      if (used != text.size()) Reject(decl, text, where);
      return CoerceParam(decl, x, where);
    }
    case ParamKind::kBool: {
      std::string lower = text;
      std::transform(lower.begin(), lower.end(), lower.begin(),
                     [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
      if (lower == "true" || lower == "yes" || lower == "on" || lower == "1") return true;
      if (lower == "false" || lower == "no" || lower == "off" || lower == "0") return false;
      Reject(decl, text, where);
    }
    case ParamKind::kString:
    case ParamKind::kChoice:
      return CoerceParam(decl, text, where);
  }
  Reject(decl, text, where);
}

std::string DidYouMean(const std::string& name, const std::vector<std::string>& candidates) {
  std::string best;
  // Names are short; a long text is no misspelling of one (and the edit
  // distance is quadratic).
  if (name.size() > 128) return best;
  std::size_t best_distance = std::max<std::size_t>(2, name.size() / 3) + 1;
  for (const auto& c : candidates) {
    const std::size_t d = EditDistance(name, c);
    if (d < best_distance) {
      best_distance = d;
      best = c;
    }
  }
  return best;
}

bool CheckParamValue(const ParamDecl& decl, const nlohmann::json& value, std::string* error) {
  try {
    CoerceParam(decl, value, "");
    return true;
  } catch (const InputError& e) {
    if (error) *error = e.problem();
    return false;
  }
}

bool OptionRule(bool holds, std::string* error, const std::string& message) {
  if (!holds && error) *error = message;
  return holds;
}

bool OptionBelow(std::string* error, const std::string& a, double a_value, const std::string& b,
                 double b_value, const std::string& why) {
  return OptionRule(a_value < b_value, error,
                    a + " = " + Significant(a_value) + " must be below " + b + " = " + Significant(b_value) +
                        (why.empty() ? "" : " (" + why + ")"));
}

bool OptionAbove(std::string* error, const std::string& a, double a_value, const std::string& b,
                 double b_value, const std::string& why) {
  return OptionRule(a_value > b_value, error,
                    a + " = " + Significant(a_value) + " must be above " + b + " = " + Significant(b_value) +
                        (why.empty() ? "" : " (" + why + ")"));
}

bool OptionAtMost(std::string* error, const std::string& a, double a_value, const std::string& b,
                  double b_value, const std::string& why) {
  return OptionRule(a_value <= b_value, error,
                    a + " = " + Significant(a_value) + " exceeds " + b + " = " + Significant(b_value) +
                        (why.empty() ? "" : " (" + why + ")"));
}

const ParamDecl& FindParamDecl(const std::map<std::string, ParamDecl>& decls,
                               const std::string& name, const std::string& where) {
  auto it = decls.find(name);
  if (it != decls.end()) return it->second;
  std::vector<std::string> names;
  for (const auto& [n, _] : decls) names.push_back(n);
  std::string message = "unknown parameter '" + Excerpt(name) + "'";
  const std::string near = DidYouMean(name, names);
  if (!near.empty()) {
    message += " (did you mean '" + near + "'?)";
  } else {
    message += "; `demoplan params` lists them all";
  }
  throw InputError(where, message);
}

nlohmann::json ParseParamsFile(const std::string& text, const std::string& file,
                               const std::map<std::string, ParamDecl>& decls) {
  nlohmann::json values = nlohmann::json::object();
  const YAML::Node root = ParseYamlStrict(text, file);
  if (root.IsNull()) return values;  // an empty file sets nothing
  if (!root.IsMap()) {
    throw InputError(YamlPlace(file, root),
                     "expected a mapping of stage names to parameters (e.g. `neighbours: {k: 10}`)");
  }
  std::map<std::string, std::string> set_at;  // full name -> where the file set it
  const auto apply = [&](const std::string& name, const YAML::Node& value) {
    const std::string where = YamlPlace(file, value);
    const ParamDecl& decl = FindParamDecl(decls, name, where);
    const auto [first, inserted] = set_at.emplace(name, where);
    if (!inserted) {
      throw InputError(where, "parameter '" + name + "' is set twice (first at " + first->second +
                                  ")");
    }
    if (!value.IsScalar()) {
      throw InputError(where, name + ": expected " + decl.Allowed() + ", got a " +
                                  (value.IsSequence() ? "list" : value.IsMap() ? "mapping" : "null"));
    }
    values[name] = ParseParamText(decl, value.Scalar(), where);
  };
  for (const auto& entry : root) {
    const std::string key = entry.first.Scalar();
    if (entry.second.IsMap()) {
      for (const auto& inner : entry.second) apply(key + "." + inner.first.Scalar(), inner.second);
    } else {
      apply(key, entry.second);
    }
  }
  return values;
}

}  // namespace demoplan
