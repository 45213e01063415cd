#include "pipeline/stage_graph.h"

#include <algorithm>
#include <functional>
#include <set>
#include <stdexcept>

namespace demoplan {

namespace {

// The stages an input can name: itself, or every choice of its template's
// parameter. Throws logic_error for a template the stage cannot fill.
std::vector<std::string> InputCandidates(const StageDef& s, const std::string& input) {
  const std::string param = InputTemplateParam(input);
  if (param.empty()) return {input};
  for (const auto& p : s.params) {
    if (p.name != param) continue;
    if (p.kind != ParamKind::kChoice) break;
    std::vector<std::string> names;
    for (const auto& choice : p.choices) names.push_back(BindInput(input, choice));
    return names;
  }
  throw std::logic_error("stage graph: input '" + input + "' of '" + s.name +
                         "' names a parameter that is not one of its choice parameters");
}

}  // namespace

std::string InputTemplateParam(const std::string& input) {
  const std::size_t open = input.find('{');
  const std::size_t close = input.find('}', open);
  if (open == std::string::npos || close == std::string::npos) return "";
  return input.substr(open + 1, close - open - 1);
}

std::string BindInput(const std::string& input, const std::string& value) {
  const std::size_t open = input.find('{');
  const std::size_t close = input.find('}', open);
  return input.substr(0, open) + value + input.substr(close + 1);
}

StageGraph::StageGraph(std::vector<StageDef> stages) {
  std::map<std::string, const StageDef*> by_name;
  for (const auto& s : stages) {
    if (!by_name.emplace(s.name, &s).second) {
      throw std::logic_error("stage graph: stage '" + s.name + "' is declared twice");
    }
  }
  // Depth-first topological sort; keeps declaration order among independents.
  std::map<std::string, int> state;  // 0 unvisited, 1 on stack, 2 done
  std::vector<StageDef> ordered;
  std::function<void(const StageDef&)> visit = [&](const StageDef& s) {
    if (state[s.name] == 2) return;
    if (state[s.name] == 1) throw std::logic_error("stage graph: cycle through '" + s.name + "'");
    state[s.name] = 1;
    for (const auto& input : s.inputs) {
      if (!InputTemplateParam(input).empty()) bound_ = false;
      for (const auto& candidate : InputCandidates(s, input)) {
        auto it = by_name.find(candidate);
        if (it == by_name.end()) {
          throw std::logic_error("stage graph: '" + s.name + "' reads unknown stage '" +
                                 candidate + "'");
        }
        visit(*it->second);
      }
    }
    state[s.name] = 2;
    ordered.push_back(s);
  };
  for (const auto& s : stages) visit(s);
  stages_ = std::move(ordered);
  for (std::size_t i = 0; i < stages_.size(); ++i) index_[stages_[i].name] = i;

  for (const auto& s : stages_) {
    for (const auto& p : s.params) {
      auto [it, inserted] = params_.emplace(p.name, p);
      if (!inserted && (it->second.kind != p.kind || it->second.default_value != p.default_value ||
                        it->second.choices != p.choices)) {
        throw std::logic_error("stage graph: parameter '" + p.name +
                               "' is declared differently by two stages");
      }
    }
  }
}

StageGraph StageGraph::Bind(const nlohmann::json& resolved) const {
  std::vector<StageDef> stages = stages_;
  for (auto& s : stages) {
    for (auto& input : s.inputs) {
      const std::string param = InputTemplateParam(input);
      if (!param.empty()) input = BindInput(input, resolved.at(param).get<std::string>());
    }
  }
  return StageGraph(std::move(stages));
}

const StageDef& StageGraph::Get(const std::string& name) const {
  auto it = index_.find(name);
  if (it == index_.end()) {
    // Groups ("embed") are candidates too: a misspelt group is answered
    // with its stages.
    std::vector<std::string> names;
    std::map<std::string, std::string> members;  // group -> 'a', 'b' (quoted, unclosed)
    for (const auto& s : stages_) {
      names.push_back(s.name);
      const std::size_t dot = s.name.find('.');
      if (dot == std::string::npos) continue;
      std::string& list = members[s.name.substr(0, dot)];
      list += (list.empty() ? "'" : "', '") + s.name;
    }
    for (const auto& [group, _] : members) names.push_back(group);
    const std::string near = DidYouMean(name, names);
    std::string hint;
    if (members.count(near)) {
      hint = " (did you mean one of " + members.at(near) + "'?)";
    } else if (!near.empty()) {
      hint = " (did you mean '" + near + "'?)";
    }
    throw InputError("stage", "unknown stage '" + name + "'" + hint);
  }
  return stages_[it->second];
}

std::vector<std::string> StageGraph::Upstream(const std::string& name) const {
  std::set<std::string> wanted;
  std::function<void(const std::string&)> add = [&](const std::string& n) {
    if (!wanted.insert(n).second) return;
    const StageDef& s = Get(n);
    for (const auto& input : s.inputs) {
      for (const auto& candidate : InputCandidates(s, input)) add(candidate);
    }
  };
  add(name);
  std::vector<std::string> ordered;
  for (const auto& s : stages_) {
    if (wanted.count(s.name)) ordered.push_back(s.name);
  }
  return ordered;
}

std::vector<std::string> StageGraph::UpstreamOfTarget(const std::string& target) const {
  if (Has(target)) return Upstream(target);
  std::set<std::string> wanted;
  for (const auto& s : stages_) {
    if (s.name.rfind(target + ".", 0) != 0) continue;
    for (const auto& u : Upstream(s.name)) wanted.insert(u);
  }
  if (wanted.empty()) Get(target);  // throws, with the nearest name
  std::vector<std::string> ordered;
  for (const auto& s : stages_) {
    if (wanted.count(s.name)) ordered.push_back(s.name);
  }
  return ordered;
}

std::vector<std::string> StageGraph::Downstream(const std::string& name) const {
  std::set<std::string> reached{name};
  std::vector<std::string> ordered;
  for (const auto& s : stages_) {
    if (s.name == name) continue;
    bool reads = false;
    for (const auto& input : s.inputs) {
      for (const auto& candidate : InputCandidates(s, input)) reads |= reached.count(candidate) > 0;
    }
    if (reads) {
      reached.insert(s.name);
      ordered.push_back(s.name);
    }
  }
  return ordered;
}

}  // namespace demoplan
