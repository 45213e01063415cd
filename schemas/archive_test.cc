#include "schemas/archive.h"

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/error.h"
#include "schemas/embedding.h"
#include "schemas/plans.h"
#include "schemas/schema.h"
#include "schemas/trajectories.h"

namespace demoplan {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

Trajectories Sessions(const std::vector<int>& lengths, bool rated) {
  Trajectories t;
  t.channel_names = {"a", "b", "c"};
  t.channel_units = {"rad", "rad", "m"};
  for (std::size_t s = 0; s < lengths.size(); ++s) {
    Session session;
    session.id = "s" + std::to_string(s);
    session.demonstrator = "d" + std::to_string(s % 2);
    session.time_s = Eigen::VectorXd::LinSpaced(lengths[s], 0.0, 1.0);
    session.q = Eigen::MatrixXd::Random(lengths[s], 3);
    if (rated && s == 1) session.rating = 4.5;
    t.sessions.push_back(session);
  }
  return t;
}

// Sessions of every length (none among them empty or all empty) come back
// as they went in, and the ragged datasets are the sessions stacked.
TEST(Archive, RaggedSessionsRoundTrip) {
  for (const auto& lengths : std::vector<std::vector<int>>{{}, {0}, {1}, {3, 0, 5}, {7, 1, 1, 2}}) {
    for (bool rated : {false, true}) {
      const Trajectories t = Sessions(lengths, rated && lengths.size() > 1);
      const Artifact a = t.ToArtifact();
      std::vector<std::int64_t> offsets{0};
      for (int n : lengths) offsets.push_back(offsets.back() + n);
      EXPECT_EQ(a.GetInts("session_offsets"), offsets);
      EXPECT_EQ(a.GetMatrix("q"), t.Stacked());
      EXPECT_EQ(a.Has("session_rating"), rated && lengths.size() > 1);
      const Trajectories u = Trajectories::FromArtifact(a);
      ASSERT_EQ(u.sessions.size(), lengths.size());
      for (std::size_t s = 0; s < lengths.size(); ++s) {
        EXPECT_EQ(u.sessions[s].q, t.sessions[s].q);
        EXPECT_EQ(u.sessions[s].time_s, t.sessions[s].time_s);
        EXPECT_EQ(u.sessions[s].demonstrator, t.sessions[s].demonstrator);
        EXPECT_EQ(std::isnan(u.sessions[s].rating), std::isnan(t.sessions[s].rating));
      }
      // Unknown limits are written as NaN, one per channel.
      EXPECT_EQ(a.GetVector("channel_lower").size(), 3);
      EXPECT_TRUE(a.GetVector("channel_lower").array().isNaN().all());
      EXPECT_EQ(u.ToArtifact().ComputeContentHash(), a.ComputeContentHash());
    }
  }
}

TEST(Archive, OffsetsThatDoNotIndexTheirDatasetNameBoth) {
  Artifact a = Sessions({3, 4}, false).ToArtifact();
  a.PutInts("session_offsets", {0, 5, 4});  // decreasing
  a.set_source("t.h5");
  EXPECT_THAT([&] { Trajectories::FromArtifact(a); },
              ThrowsMessage<InputError>(AllOf(HasSubstr("t.h5"), HasSubstr("'session_offsets'"),
                                              HasSubstr("never decrease"))));
  a.PutInts("session_offsets", {1, 3, 7});  // not from 0
  EXPECT_THAT([&] { Trajectories::FromArtifact(a); },
              ThrowsMessage<InputError>(HasSubstr("start at 0")));
}

TEST(Archive, ReadingValidatesAnInMemoryArtifactToo) {
  Artifact a = Sessions({3, 4}, false).ToArtifact();
  Artifact missing(a.type(), a.schema_version());
  for (const auto& [name, array] : a.arrays()) {
    if (name != "session_task") missing.Set(name, array);
  }
  missing.meta() = a.meta();
  EXPECT_THAT([&] { Trajectories::FromArtifact(missing); },
              ThrowsMessage<InputError>(HasSubstr("dataset 'session_task' is missing")));
  Artifact no_meta = a;
  no_meta.meta().erase("processing");
  EXPECT_THAT([&] { Trajectories::FromArtifact(no_meta); },
              ThrowsMessage<InputError>(HasSubstr("meta key 'processing' is missing")));
  EXPECT_THAT([&] { Plans::FromArtifact(a); },
              ThrowsMessage<InputError>(HasSubstr("is a 'trajectories' artifact, expected 'plans'")));
}

TEST(Archive, MetaOfTheWrongKindIsAnInputError) {
  Embeddings e;
  e.dmax = 2;
  MethodEmbedding& m = e.methods["svd"];
  m.coords = Eigen::MatrixXd::Random(4, 2);
  m.eigenvalues = Eigen::Vector2d(2, 1);
  m.point_index = {0, 1, 2, 3};
  Artifact a = e.ToArtifact();
  EXPECT_EQ(Embeddings::FromArtifact(a).methods.at("svd").coords, m.coords);
  a.meta()["dmax"] = "two";
  EXPECT_THAT([&] { Embeddings::FromArtifact(a); },
              ThrowsMessage<InputError>(HasSubstr("meta key 'dmax'")));
}

// Plans of different lengths, with and without a start configuration: the
// start_q row of a planning-space start is NaN and reads back empty.
TEST(Archive, PlansRoundTripThroughColumnsRowsAndRaggedSamples) {
  Plans plans;
  plans.embedding = "isomap";
  plans.channel_names = {"j1", "j2"};
  for (int p = 0; p < 4; ++p) {
    Plan plan;
    plan.start_kind = p % 2 ? "query" : "demonstration";
    plan.outcome = p == 2 ? "refused" : "succeeded";
    plan.start_outside = p == 3;
    plan.start_point = Eigen::Vector2d(p, -p);
    if (p % 2 == 0) plan.start_q = Eigen::Vector2d(0.1 * p, 0.2);
    const int n = p == 2 ? 0 : 2 + p;
    plan.planning = Eigen::MatrixX2d::Random(n, 2);
    plan.q = Eigen::MatrixXd::Random(n, 2);
    plan.time_s = Eigen::VectorXd::LinSpaced(n, 0.0, 1.0);
    plan.region.assign(n, p);
    plan.lifted.assign(n, 1);
    plan.regions_visited.assign(p, 7);
    plan.margin = p == 2 ? std::nan("") : 0.5;
    plans.plans.push_back(plan);
  }
  const Artifact a = plans.ToArtifact();
  EXPECT_EQ(a.GetInts("plans/offsets"), (std::vector<std::int64_t>{0, 2, 5, 5, 10}));
  EXPECT_EQ(a.GetInts("plans/regions_offsets"), (std::vector<std::int64_t>{0, 0, 1, 3, 6}));
  EXPECT_EQ(a.GetBytes("plans/start_outside"), (std::vector<std::uint8_t>{0, 0, 0, 1}));
  EXPECT_TRUE(a.GetMatrix("plans/start_q").row(1).array().isNaN().all());
  const Plans back = Plans::FromArtifact(a);
  ASSERT_EQ(back.plans.size(), 4u);
  for (std::size_t p = 0; p < 4; ++p) {
    const Plan& x = plans.plans[p];
    const Plan& y = back.plans[p];
    EXPECT_EQ(y.start_kind, x.start_kind);
    EXPECT_EQ(y.outcome, x.outcome);
    EXPECT_EQ(y.start_outside, x.start_outside);
    EXPECT_EQ(y.start_point, x.start_point);
    EXPECT_EQ(y.start_q.size(), x.start_q.size());
    if (x.start_q.size() > 0) {
      EXPECT_EQ(y.start_q, x.start_q);
    }
    EXPECT_EQ(y.planning, x.planning);
    EXPECT_EQ(y.q, x.q);
    EXPECT_EQ(y.time_s, x.time_s);
    EXPECT_EQ(y.region, x.region);
    EXPECT_EQ(y.lifted, x.lifted);
    EXPECT_EQ(y.regions_visited, x.regions_visited);
    EXPECT_EQ(std::isnan(y.margin), std::isnan(x.margin));
  }
  EXPECT_EQ(back.ToArtifact().ComputeContentHash(), a.ComputeContentHash());
}

// What a writer puts in is what the schema declares: every dataset and meta
// key it writes is listed, with the dtype listed, for every type.
TEST(Archive, EveryWrittenDatasetIsDeclared) {
  const Artifact a = Sessions({2, 3}, true).ToArtifact();
  const nlohmann::json* schema = FindSchema(a.type(), a.schema_version());
  ASSERT_NE(schema, nullptr);
  for (const auto& [name, array] : a.arrays()) {
    bool declared = false;
    for (const auto& d : schema->at("datasets")) {
      if (d.at("name") == name) {
        declared = true;
        EXPECT_EQ(d.at("dtype"), DTypeName(array.dtype())) << name;
        EXPECT_EQ(d.at("shape").size(), array.shape.size()) << name;
      }
    }
    EXPECT_TRUE(declared) << name;
  }
  for (const auto& [key, value] : a.meta().items()) {
    EXPECT_TRUE(schema->at("meta").at("description").contains(key)) << key;
  }
}

}  // namespace
}  // namespace demoplan
