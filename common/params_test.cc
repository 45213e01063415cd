#include "common/params.h"

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace demoplan {
namespace {

using ::testing::HasSubstr;
using ::testing::StrEq;
using ::testing::ThrowsMessage;

struct ToyOptions {
  int k = 8;
  int landmarks = 0;
  double lambda = 100.0;
  bool trim = true;
  std::string smoother = "whittaker";
};

const ParamTable<ToyOptions>& Table() {
  static const ParamTable<ToyOptions> table =
      ParamTable<ToyOptions>("toy")
          .Int("k", &ToyOptions::k, 1, 1000, "neighbours")
          .Int("landmarks", &ToyOptions::landmarks, 0, 1e7, "landmarks", {{"auto", -1}})
          .Double("lambda", &ToyOptions::lambda, 0, 1e12, "smoothing")
          .Bool("trim", &ToyOptions::trim, "trim idle")
          .Choice("smoother", &ToyOptions::smoother, {"none", "whittaker", "savgol"}, "smoother");
  return table;
}

TEST(Params, DefaultsComeFromTheStruct) {
  const auto& decls = Table().Decls();
  ASSERT_EQ(decls.size(), 5u);
  EXPECT_EQ(decls[0].name, "toy.k");
  EXPECT_EQ(decls[0].default_value, 8);
  EXPECT_EQ(decls[4].default_value, "whittaker");
  EXPECT_EQ(Table().ToJson(ToyOptions{})["toy.landmarks"], 0);
}

TEST(Params, TextIsCoercedToTheDeclaredType) {
  const auto& d = Table().Decls();
  EXPECT_EQ(ParseParamText(d[0], "10", "--set"), 10);
  EXPECT_EQ(ParseParamText(d[1], "auto", "--set"), "auto");
  EXPECT_EQ(ParseParamText(d[2], "1e3", "--set").get<double>(), 1000.0);
  EXPECT_EQ(ParseParamText(d[3], "no", "--set"), false);
  // An integer given for a float is stored as a float, so keys agree.
  EXPECT_TRUE(CoerceParam(d[2], 5, "file").is_number_float());
  ToyOptions o = Table().Parse({{"toy.landmarks", "auto"}, {"toy.k", 3}});
  EXPECT_EQ(o.landmarks, -1);
  EXPECT_EQ(o.k, 3);
  EXPECT_EQ(Table().ToJson(o)["toy.landmarks"], "auto");
}

TEST(Params, BadValuesNameTheParameterAndWhatIsAllowed) {
  const auto& d = Table().Decls();
  EXPECT_THAT([&] { ParseParamText(d[0], "0", "--set"); },
              ThrowsMessage<InputError>(StrEq("--set: toy.k = 0: expected an integer in [1, 1000]")));
  EXPECT_THROW(ParseParamText(d[0], "8.5", "--set"), InputError);
  EXPECT_THROW(ParseParamText(d[0], "abc", "--set"), InputError);
  EXPECT_THROW(ParseParamText(d[2], "nan", "--set"), InputError);
  EXPECT_THAT([&] { ParseParamText(d[4], "savgo", "params.yaml"); },
              ThrowsMessage<InputError>(HasSubstr("did you mean 'savgol'")));
}

TEST(Params, TheTableChecksFieldsSetInCode) {
  ToyOptions o;
  std::string error;
  EXPECT_TRUE(Table().Check(o, &error)) << error;
  o.landmarks = -1;  // the "auto" keyword's sentinel
  EXPECT_TRUE(Table().Check(o, &error)) << error;
  o.k = 0;
  EXPECT_FALSE(Table().Check(o, &error));
  EXPECT_EQ(error, "toy.k = 0: expected an integer in [1, 1000]");
  o = ToyOptions{};
  o.lambda = std::nan("");
  EXPECT_FALSE(Table().Check(o, &error));
  EXPECT_NE(error.find("toy.lambda"), std::string::npos) << error;
  o = ToyOptions{};
  o.smoother = "kalman";
  EXPECT_FALSE(Table().Check(o, &error));
  EXPECT_EQ(error, "toy.smoother = kalman: expected one of none, whittaker, savgol");
  EXPECT_FALSE(Table().Check(o, nullptr));
}

TEST(Params, CrossFieldRulesNameBothFields) {
  std::string error;
  EXPECT_TRUE(OptionBelow(&error, "a", 2, "b", 3));
  EXPECT_FALSE(OptionBelow(&error, "a", 3, "b", 3));
  EXPECT_EQ(error, "a = 3 must be below b = 3");
  EXPECT_FALSE(OptionAbove(&error, "a", 3, "b", 3, "why"));
  EXPECT_EQ(error, "a = 3 must be above b = 3 (why)");
  EXPECT_TRUE(OptionAtMost(&error, "a", 3, "b", 3));
  EXPECT_FALSE(OptionAtMost(&error, "a", 0.6, "b", 0.5));
  EXPECT_EQ(error, "a = 0.6 exceeds b = 0.5");
}

TEST(Params, DidYouMeanFindsNearNames) {
  EXPECT_EQ(DidYouMean("neighbours.kk", {"neighbours.k", "embed.dims"}), "neighbours.k");
  EXPECT_EQ(DidYouMean("zzzzzz", {"neighbours.k", "embed.dims"}), "");
}

}  // namespace
}  // namespace demoplan
