#ifndef DEMOPLAN_SCHEMAS_PLANS_H_
#define DEMOPLAN_SCHEMAS_PLANS_H_

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "schemas/artifact.h"

namespace demoplan {

// One plan: from a start to the goal region, sampled in the planning space,
// lifted to joint space and timed.
struct Plan {
  // Where the start came from: "demonstration" (a session's first
  // configuration), "random-cell" (a seeded random safe cell) or "query".
  std::string start_kind;
  std::string start_label;  // session id, "cell 1234", ...
  // plan.policy for a start outside every region, and what happened:
  // "succeeded", "refused" (start outside, policy refuse) or "failed" (a
  // check failed or the goal is unreachable); `reason` says why, or how an
  // outside start was brought in.
  std::string policy;
  std::string outcome;
  std::string reason;
  bool start_outside = false;  // the start lay in no region
  Eigen::Vector2d start_point = Eigen::Vector2d::Zero();  // planning space
  Eigen::VectorXd start_q;  // the start configuration, when the start was one

  // The samples (S): planning-space point, configuration, time from the
  // start, region (-1 outside every region), and whether the configuration
  // was lifted (1) or interpolated in joint space toward the lifted path (0:
  // the start configuration itself and an approach from outside).
  Eigen::MatrixX2d planning;
  Eigen::MatrixXd q;
  Eigen::VectorXd time_s;
  std::vector<std::int32_t> region;
  std::vector<std::uint8_t> lifted;
  std::vector<std::int32_t> regions_visited;  // in order

  // Metrics (NaN when there is no plan or no limit): the smallest distance
  // of any sample to a joint limit (channel units) and as a fraction of
  // that joint's range, the joint-space path length, the largest joint
  // acceleration (finite differences of the timed samples) and duration.
  double margin = 0.0;
  double margin_fraction = 0.0;
  double path_length = 0.0;
  double max_acceleration = 0.0;
  double duration_s = 0.0;

  bool succeeded() const { return outcome == "succeeded"; }
  int samples() const { return static_cast<int>(q.rows()); }
};

// The `plans` artifact: the plans of one run, and the summary metrics that
// compare them with the demonstrations' own.
struct Plans {
  static constexpr const char* kType = "plans";
  static constexpr int kVersion = 1;
  static const char* const kDescription;

  std::string embedding;
  std::vector<std::string> channel_names;
  std::vector<Plan> plans;
  // attempted, succeeded, success_rate, margins and lengths of plans and
  // demonstrations (see plan.h); copied into summary.json by the report.
  nlohmann::json metrics = nlohmann::json::object();
  std::string summary;

  Artifact ToArtifact() const;
  static Plans FromArtifact(const Artifact& artifact);
  // The field list (schemas/archive.h) and the schema it declares.
  template <class Archive>
  void Serialize(Archive& ar);
  static SchemaSpec Schema();
};

}  // namespace demoplan

#endif  // DEMOPLAN_SCHEMAS_PLANS_H_
