#ifndef DEMOPLAN_COMMON_PARAMS_H_
#define DEMOPLAN_COMMON_PARAMS_H_

#include <functional>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/error.h"

namespace demoplan {

enum class ParamKind { kInt, kDouble, kBool, kString, kChoice };

// One parameter, declared once: its full name ("neighbours.k"), type,
// default, range or choices and one line of meaning. The declaration feeds
// `--set`, the parameters file, `demoplan params`, validation and cache keys.
struct ParamDecl {
  std::string name;
  ParamKind kind = ParamKind::kInt;
  nlohmann::json default_value;
  double min = -std::numeric_limits<double>::infinity();  // inclusive
  double max = std::numeric_limits<double>::infinity();   // inclusive
  // kChoice: the allowed values. kInt: words accepted instead of a number
  // ("auto"), each standing for an integer sentinel.
  std::vector<std::string> choices;
  std::map<std::string, int> keywords;
  std::string meaning;

  std::string group() const { return name.substr(0, name.find('.')); }
  std::string TypeName() const;   // "int", "float", "bool", "string", "choice"
  std::string Allowed() const;    // "an integer in [1, 1000]", "one of none, savgol"
};

// Turns a given value (from YAML, JSON or `--set` text) into the declared
// type: "10" -> 10 for an int, 1 -> 1.0 for a float, "yes" -> true. Throws
// InputError naming `where`, the parameter, the value and what is allowed.
nlohmann::json CoerceParam(const ParamDecl& decl, const nlohmann::json& value,
                           const std::string& where);
// The same from command-line text (numbers, booleans, words).
nlohmann::json ParseParamText(const ParamDecl& decl, const std::string& text,
                              const std::string& where);
// The closest name by edit distance, or "" when none is close.
std::string DidYouMean(const std::string& name, const std::vector<std::string>& candidates);
std::string FormatParamValue(const nlohmann::json& value);

// The declaration of `name` among `decls`; throws InputError naming `where`
// for an unknown name, with the nearest one ("did you mean").
// True when `value` (as a table's getter gives it) is one `decl` allows;
// otherwise false with "neighbours.k = 0: expected an integer in [1, 1000]"
// in *error (when error is not null).
bool CheckParamValue(const ParamDecl& decl, const nlohmann::json& value, std::string* error);

// The rules of an Options::Check that tie fields together, one line each
// (as Ceres' OPTION_LT_OPTION): `holds`, or false with `message` in *error.
bool OptionRule(bool holds, std::string* error, const std::string& message);
// "a = 9 must be below b = 9": a < b.
bool OptionBelow(std::string* error, const std::string& a, double a_value, const std::string& b,
                 double b_value, const std::string& why = "");
// "a = 5 must be above b = 10": a > b.
bool OptionAbove(std::string* error, const std::string& a, double a_value, const std::string& b,
                 double b_value, const std::string& why = "");
// "a = 0.6 exceeds b = 0.5": a <= b.
bool OptionAtMost(std::string* error, const std::string& a, double a_value, const std::string& b,
                  double b_value, const std::string& why = "");

const ParamDecl& FindParamDecl(const std::map<std::string, ParamDecl>& decls,
                               const std::string& name, const std::string& where);

// The values a parameters file sets (YAML, nested `stage: {param: v}` or
// flat `stage.param: v`), each coerced to its declaration: full name ->
// value. `file` names the text in messages. Throws InputError with
// file:line:column for malformed YAML, unknown names, wrong types, values
// out of range, a key that is not a plain name and a parameter set twice.
nlohmann::json ParseParamsFile(const std::string& text, const std::string& file,
                               const std::map<std::string, ParamDecl>& decls);

// The parameter declarations of one Options struct, bound to its fields:
//
//   static const ParamTable<NeighboursOptions> table =
//       ParamTable<NeighboursOptions>("neighbours")
//           .Int("k", &NeighboursOptions::k, 1, 1000, "spatial neighbours per point");
//
// Defaults are the struct's own initialisers. A name with a dot
// ("planning.embedding") belongs to another group shared by several stages.
template <class Options>
class ParamTable {
 public:
  explicit ParamTable(std::string group) : group_(std::move(group)) {}

  ParamTable& Int(const std::string& name, int Options::*field, double lo, double hi,
                  const std::string& meaning, std::map<std::string, int> keywords = {}) {
    ParamDecl d = Base(name, ParamKind::kInt, meaning);
    d.min = lo;
    d.max = hi;
    d.keywords = keywords;
    for (const auto& [word, _] : keywords) d.choices.push_back(word);
    Add(std::move(d),
        [field](Options& o, const nlohmann::json& v) {
          o.*field = v.is_string() ? 0 : v.get<int>();
        },
        [field, keywords](const Options& o) -> nlohmann::json {
          for (const auto& [word, sentinel] : keywords) {
            if (o.*field == sentinel) return word;
          }
          return o.*field;
        },
        keywords);
    return *this;
  }
  ParamTable& Double(const std::string& name, double Options::*field, double lo, double hi,
                     const std::string& meaning) {
    ParamDecl d = Base(name, ParamKind::kDouble, meaning);
    d.min = lo;
    d.max = hi;
    Add(std::move(d), [field](Options& o, const nlohmann::json& v) { o.*field = v.get<double>(); },
        [field](const Options& o) -> nlohmann::json { return o.*field; });
    return *this;
  }
  ParamTable& Bool(const std::string& name, bool Options::*field, const std::string& meaning) {
    Add(Base(name, ParamKind::kBool, meaning),
        [field](Options& o, const nlohmann::json& v) { o.*field = v.get<bool>(); },
        [field](const Options& o) -> nlohmann::json { return o.*field; });
    return *this;
  }
  ParamTable& String(const std::string& name, std::string Options::*field,
                     const std::string& meaning) {
    Add(Base(name, ParamKind::kString, meaning),
        [field](Options& o, const nlohmann::json& v) { o.*field = v.get<std::string>(); },
        [field](const Options& o) -> nlohmann::json { return o.*field; });
    return *this;
  }
  ParamTable& Choice(const std::string& name, std::string Options::*field,
                     std::vector<std::string> choices, const std::string& meaning) {
    ParamDecl d = Base(name, ParamKind::kChoice, meaning);
    d.choices = std::move(choices);
    Add(std::move(d),
        [field](Options& o, const nlohmann::json& v) { o.*field = v.get<std::string>(); },
        [field](const Options& o) -> nlohmann::json { return o.*field; });
    return *this;
  }

  const std::string& group() const { return group_; }
  const std::vector<ParamDecl>& Decls() const { return decls_; }

  // Options from resolved values (full name -> value, already coerced);
  // a missing name keeps its default.
  Options Parse(const nlohmann::json& values) const {
    Options options;
    for (std::size_t i = 0; i < decls_.size(); ++i) {
      auto it = values.find(decls_[i].name);
      if (it == values.end()) continue;
      if (it->is_string() && keyword_maps_[i].count(it->get<std::string>())) {
        setters_[i](options, keyword_maps_[i].at(it->get<std::string>()));
      } else {
        setters_[i](options, *it);
      }
    }
    return options;
  }
  // True when every field holds a value its declaration allows (range,
  // choices, keywords): the one place ranges are checked, so that an
  // Options built in code is held to what `--set` is held to.
  bool Check(const Options& options, std::string* error) const {
    for (std::size_t i = 0; i < decls_.size(); ++i) {
      if (!CheckParamValue(decls_[i], getters_[i](options), error)) return false;
    }
    return true;
  }
  nlohmann::json ToJson(const Options& options) const {
    nlohmann::json values = nlohmann::json::object();
    for (std::size_t i = 0; i < decls_.size(); ++i) values[decls_[i].name] = getters_[i](options);
    return values;
  }

 private:
  ParamDecl Base(const std::string& name, ParamKind kind, const std::string& meaning) const {
    ParamDecl d;
    d.name = name.find('.') == std::string::npos ? group_ + "." + name : name;
    d.kind = kind;
    d.meaning = meaning;
    return d;
  }
  void Add(ParamDecl decl, std::function<void(Options&, const nlohmann::json&)> set,
           std::function<nlohmann::json(const Options&)> get,
           std::map<std::string, int> keywords = {}) {
    decl.default_value = get(Options{});
    decls_.push_back(std::move(decl));
    setters_.push_back(std::move(set));
    getters_.push_back(std::move(get));
    keyword_maps_.push_back(std::move(keywords));
  }

  std::string group_;
  std::vector<ParamDecl> decls_;
  std::vector<std::function<void(Options&, const nlohmann::json&)>> setters_;
  std::vector<std::function<nlohmann::json(const Options&)>> getters_;
  std::vector<std::map<std::string, int>> keyword_maps_;
};

}  // namespace demoplan

#endif  // DEMOPLAN_COMMON_PARAMS_H_
