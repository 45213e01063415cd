#include "schemas/plans.h"

#include <limits>

#include "schemas/error.h"
#include "schemas/schema.h"

namespace demoplan {

Artifact Plans::ToArtifact() const {
  Artifact a(kType, CurrentSchemaVersion(kType));
  const auto p = static_cast<Eigen::Index>(plans.size());
  const auto c = static_cast<Eigen::Index>(channel_names.size());
  Eigen::Index s_total = 0;
  for (const Plan& plan : plans) s_total += plan.q.rows();

  std::vector<std::int64_t> offsets{0}, region_offsets{0};
  std::vector<std::string> kind, label, policy, outcome, reason;
  std::vector<std::uint8_t> outside;
  std::vector<double> margin, fraction, length, acceleration, duration;
  std::vector<std::int32_t> visited, sample_region;
  std::vector<std::uint8_t> sample_lifted;
  Eigen::MatrixXd start_point(p, 2), start_q(p, c), planning(s_total, 2), q(s_total, c);
  Eigen::VectorXd time(s_total);
  Eigen::Index row = 0;
  for (Eigen::Index i = 0; i < p; ++i) {
    const Plan& plan = plans[static_cast<std::size_t>(i)];
    if (plan.q.cols() != c && plan.q.rows() > 0) {
      throw std::logic_error("plan has " + std::to_string(plan.q.cols()) + " channels, expected " +
                             std::to_string(c));
    }
    kind.push_back(plan.start_kind);
    label.push_back(plan.start_label);
    policy.push_back(plan.policy);
    outcome.push_back(plan.outcome);
    reason.push_back(plan.reason);
    outside.push_back(plan.start_outside ? 1 : 0);
    margin.push_back(plan.margin);
    fraction.push_back(plan.margin_fraction);
    length.push_back(plan.path_length);
    acceleration.push_back(plan.max_acceleration);
    duration.push_back(plan.duration_s);
    start_point.row(i) = plan.start_point.transpose();
    if (plan.start_q.size() == c) {
      start_q.row(i) = plan.start_q.transpose();
    } else {
      start_q.row(i).setConstant(std::numeric_limits<double>::quiet_NaN());
    }
    visited.insert(visited.end(), plan.regions_visited.begin(), plan.regions_visited.end());
    region_offsets.push_back(static_cast<std::int64_t>(visited.size()));
    const Eigen::Index n = plan.q.rows();
    if (n > 0) {
      planning.middleRows(row, n) = plan.planning;
      q.middleRows(row, n) = plan.q;
      time.segment(row, n) = plan.time_s;
    }
    sample_region.insert(sample_region.end(), plan.region.begin(), plan.region.end());
    sample_lifted.insert(sample_lifted.end(), plan.lifted.begin(), plan.lifted.end());
    row += n;
    offsets.push_back(row);
  }
  a.PutInts("plans/offsets", offsets);
  a.PutStrings("plans/start_kind", kind);
  a.PutStrings("plans/start_label", label);
  a.PutStrings("plans/policy", policy);
  a.PutStrings("plans/outcome", outcome);
  a.PutStrings("plans/reason", reason);
  a.PutBytes("plans/start_outside", outside);
  a.PutMatrix("plans/start_point", start_point);
  a.PutMatrix("plans/start_q", start_q);
  a.PutDoubles("plans/margin", margin);
  a.PutDoubles("plans/margin_fraction", fraction);
  a.PutDoubles("plans/path_length", length);
  a.PutDoubles("plans/max_acceleration", acceleration);
  a.PutDoubles("plans/duration_s", duration);
  a.PutInts("plans/regions_offsets", region_offsets);
  a.PutInt32s("plans/regions_visited", visited);
  a.PutMatrix("samples/planning", planning);
  a.PutMatrix("samples/q", q);
  a.PutVector("samples/time", time);
  a.PutInt32s("samples/region", sample_region);
  a.PutBytes("samples/lifted", sample_lifted);
  a.PutStrings("channel_names", channel_names);
  a.meta()["embedding"] = embedding;
  a.meta()["metrics"] = metrics;
  a.meta()["summary"] = summary;
  return a;
}

Plans Plans::FromArtifact(const Artifact& a) {
  if (a.type() != kType) {
    throw InputError(a.source(), "is a '" + a.type() + "' artifact, expected 'plans'");
  }
  Plans result;
  result.embedding = a.meta().at("embedding").get<std::string>();
  result.metrics = a.meta().at("metrics");
  result.summary = a.meta().value("summary", "");
  result.channel_names = a.GetStrings("channel_names");
  const auto offsets = a.GetInts("plans/offsets");
  const auto region_offsets = a.GetInts("plans/regions_offsets");
  const auto kind = a.GetStrings("plans/start_kind");
  const auto label = a.GetStrings("plans/start_label");
  const auto policy = a.GetStrings("plans/policy");
  const auto outcome = a.GetStrings("plans/outcome");
  const auto reason = a.GetStrings("plans/reason");
  const auto outside = a.GetBytes("plans/start_outside");
  const Eigen::MatrixXd start_point = a.GetMatrix("plans/start_point");
  const Eigen::MatrixXd start_q = a.GetMatrix("plans/start_q");
  const auto margin = a.GetDoubles("plans/margin");
  const auto fraction = a.GetDoubles("plans/margin_fraction");
  const auto length = a.GetDoubles("plans/path_length");
  const auto acceleration = a.GetDoubles("plans/max_acceleration");
  const auto duration = a.GetDoubles("plans/duration_s");
  const auto visited = a.GetInt32s("plans/regions_visited");
  const Eigen::MatrixXd planning = a.GetMatrix("samples/planning");
  const Eigen::MatrixXd q = a.GetMatrix("samples/q");
  const Eigen::VectorXd time = a.GetVector("samples/time");
  const auto region = a.GetInt32s("samples/region");
  const auto lifted = a.GetBytes("samples/lifted");
  const std::size_t p = kind.size();
  const auto s_total = static_cast<std::int64_t>(q.rows());
  bool ok = offsets.size() == p + 1 && region_offsets.size() == p + 1 && offsets.front() == 0 &&
            offsets.back() == s_total && region_offsets.front() == 0 &&
            region_offsets.back() == static_cast<std::int64_t>(visited.size()) &&
            planning.rows() == s_total && time.size() == s_total &&
            static_cast<std::int64_t>(region.size()) == s_total &&
            static_cast<std::int64_t>(lifted.size()) == s_total &&
            q.cols() == static_cast<Eigen::Index>(result.channel_names.size());
  for (std::size_t i = 0; ok && i < p; ++i) {
    ok = offsets[i] <= offsets[i + 1] && region_offsets[i] <= region_offsets[i + 1];
  }
  if (!ok) throw InputError(a.source(), "plans artifact is inconsistent (offsets and sizes disagree)");
  for (std::size_t i = 0; i < p; ++i) {
    Plan plan;
    plan.start_kind = kind[i];
    plan.start_label = label[i];
    plan.policy = policy[i];
    plan.outcome = outcome[i];
    plan.reason = reason[i];
    plan.start_outside = outside[i] != 0;
    const auto r = static_cast<Eigen::Index>(i);
    plan.start_point = start_point.row(r).transpose();
    if (start_q.row(r).allFinite()) plan.start_q = start_q.row(r).transpose();
    plan.margin = margin[i];
    plan.margin_fraction = fraction[i];
    plan.path_length = length[i];
    plan.max_acceleration = acceleration[i];
    plan.duration_s = duration[i];
    plan.regions_visited.assign(visited.begin() + region_offsets[i],
                                visited.begin() + region_offsets[i + 1]);
    const Eigen::Index begin = offsets[i], n = offsets[i + 1] - offsets[i];
    plan.planning = planning.middleRows(begin, n);
    plan.q = q.middleRows(begin, n);
    plan.time_s = time.segment(begin, n);
    plan.region.assign(region.begin() + begin, region.begin() + begin + n);
    plan.lifted.assign(lifted.begin() + begin, lifted.begin() + begin + n);
    result.plans.push_back(std::move(plan));
  }
  return result;
}

}  // namespace demoplan
