#include "pipeline/stage_graph.h"

#include <algorithm>
#include <functional>
#include <set>
#include <stdexcept>

namespace demoplan {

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
      auto it = by_name.find(input);
      if (it == by_name.end()) {
        throw std::logic_error("stage graph: '" + s.name + "' reads unknown stage '" + input + "'");
      }
      visit(*it->second);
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

const StageDef& StageGraph::Get(const std::string& name) const {
  auto it = index_.find(name);
  if (it == index_.end()) {
    std::vector<std::string> names;
    for (const auto& s : stages_) names.push_back(s.name);
    const std::string near = DidYouMean(name, names);
    throw InputError("stage", "unknown stage '" + name + "'" +
                                  (near.empty() ? "" : " (did you mean '" + near + "'?)"));
  }
  return stages_[it->second];
}

std::vector<std::string> StageGraph::Upstream(const std::string& name) const {
  std::set<std::string> wanted;
  std::function<void(const std::string&)> add = [&](const std::string& n) {
    if (!wanted.insert(n).second) return;
    for (const auto& input : Get(n).inputs) add(input);
  };
  add(name);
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
    if (std::any_of(s.inputs.begin(), s.inputs.end(),
                    [&](const std::string& i) { return reached.count(i) > 0; })) {
      reached.insert(s.name);
      ordered.push_back(s.name);
    }
  }
  return ordered;
}

}  // namespace demoplan
