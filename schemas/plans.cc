#include "schemas/plans.h"

#include "schemas/archive.h"

namespace demoplan {

const char* const Plans::kDescription =
    "Plans from start configurations or planning-space points to the goal region, sampled in the "
    "planning space, lifted to joint space and timed. P plans with S samples in all, C channels.";

template <class Archive>
void Plans::Serialize(Archive& ar) {
  const auto c = static_cast<std::int64_t>(channel_names.size());
  ar.Data("plans/offsets", OffsetsOf(plans, &Plan::q), {"P+1"},
          "plan p holds samples offsets[p] .. offsets[p+1]-1");
  ar.Data("plans/start_kind", ColumnOf(plans, &Plan::start_kind), {"P"},
          "demonstration, random-cell or query");
  ar.Data("plans/start_label", ColumnOf(plans, &Plan::start_label), {"P"},
          "session id, cell index or query");
  ar.Data("plans/policy", ColumnOf(plans, &Plan::policy), {"P"},
          "plan.policy for a start outside every region: refuse, nearest-region or nearest-safe");
  ar.Data("plans/outcome", ColumnOf(plans, &Plan::outcome), {"P"}, "succeeded, refused or failed");
  ar.Data("plans/reason", ColumnOf(plans, &Plan::reason), {"P"},
          "why refused or failed, or how an outside start was brought in");
  ar.Data("plans/start_outside", ColumnOf(plans, &Plan::start_outside), {"P"},
          "1 when the start lay in no region");
  ar.Data("plans/start_point", RowsOf(plans, &Plan::start_point, 2), {"P", 2},
          "the start in the planning space");
  ar.Data("plans/start_q", RowsOf(plans, &Plan::start_q, c, true), {"P", "C"},
          "the start configuration (NaN when the start was a planning-space point)");
  ar.Data("plans/margin", ColumnOf(plans, &Plan::margin), {"P"},
          "smallest distance of a sample to a joint limit (channel units; NaN: no plan or no "
          "limits)");
  ar.Data("plans/margin_fraction", ColumnOf(plans, &Plan::margin_fraction), {"P"},
          "the same as a fraction of the joint's range");
  ar.Data("plans/path_length", ColumnOf(plans, &Plan::path_length), {"P"},
          "joint-space path length (Euclidean, channel units)");
  ar.Data("plans/max_acceleration", ColumnOf(plans, &Plan::max_acceleration), {"P"},
          "largest joint acceleration (channel units / s^2)");
  ar.Data("plans/duration_s", ColumnOf(plans, &Plan::duration_s), {"P"},
          "duration of the timed plan");
  ar.Data("plans/regions_offsets", OffsetsOf(plans, &Plan::regions_visited), {"P+1"},
          "plan p visited regions_visited[regions_offsets[p] .. regions_offsets[p+1]-1]");
  ar.Data("plans/regions_visited",
          Concatenated(plans, &Plan::regions_visited, "plans/regions_offsets"), {"R"},
          "regions visited, in order");
  ar.Data("samples/planning", Concatenated(plans, &Plan::planning, "plans/offsets", 2), {"S", 2},
          "sample in the planning space");
  ar.Data("samples/q", Concatenated(plans, &Plan::q, "plans/offsets", c), {"S", "C"},
          "sample configuration");
  ar.Data("samples/time", Concatenated(plans, &Plan::time_s, "plans/offsets"), {"S"},
          "seconds from the plan's start");
  ar.Data("samples/region", Concatenated(plans, &Plan::region, "plans/offsets"), {"S"},
          "region of the sample, -1 outside every region");
  ar.Data("samples/lifted", Concatenated(plans, &Plan::lifted, "plans/offsets"), {"S"},
          "1: lifted through the triangulation; 0: the start configuration or a joint-space "
          "approach");
  ar.Data("channel_names", channel_names, {"C"}, "channel names");
  ar.Meta("embedding", embedding, "the planning embedding");
  ar.Meta("metrics", metrics,
          "attempted, succeeded, success_rate; joint-limit margins and path lengths of the plans "
          "against the demonstrations' own");
  ar.Meta("summary", summary, "one line on what the stage did");
}

SchemaSpec Plans::Schema() { return DescribeFields<Plans>(); }

Artifact Plans::ToArtifact() const { return WriteFields(*this); }

// The field list's shapes tie every dataset to P, S and C; the offsets are
// checked where they index.
Plans Plans::FromArtifact(const Artifact& a) { return ReadFields<Plans>(a); }

}  // namespace demoplan
