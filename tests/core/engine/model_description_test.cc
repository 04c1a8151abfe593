#include "core/engine/model_description.h"

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dog::engine {
namespace {

using ::testing::HasSubstr;

std::map<std::string, std::string> Complete() {
  return {{"dog.format_version", "1"},
          {"dog.architecture", "alex_fcn4s"},
          {"dog.input_encoding", "3"},
          {"dog.input_range", "15"},
          {"dog.discretized_8bit", "false"},
          {"dog.rows", "600"},
          {"dog.cols", "590"},
          {"dog.stride", "32"},
          {"dog.classes", "static,dynamic"},
          {"dog.orientation_heads", "linear"},
          {"dog.decision_threshold", "0.35"},
          {"dog.training_data", "sim v1, 12 recordings"},
          {"dog.metrics", "auc=0.93; f1=0.71"},
          {"dog.width", "48"}};
}

TEST(ModelDescriptionTest, ParsesEveryKey) {
  auto d = ParseModelDescription(Complete());
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(d->architecture, Architecture::kAlexFcn4s);
  EXPECT_EQ(d->encoding.combination, 3);
  EXPECT_EQ(d->encoding.range_t, 15.0f);
  EXPECT_FALSE(d->encoding.discretize_8bit);
  EXPECT_EQ(d->padded_rows(), 608);
  EXPECT_EQ(d->padded_cols(), 608);
  EXPECT_EQ(d->dynamic_class, 1);
  EXPECT_EQ(d->orientation_heads, OrientationHeads::kLinear);
  EXPECT_FLOAT_EQ(d->decision_threshold, 0.35f);
  EXPECT_EQ(d->metrics.at("auc"), 0.93);
  EXPECT_EQ(d->metrics.at("f1"), 0.71);
  EXPECT_EQ(d->extra.at("dog.width"), "48");
}

TEST(ModelDescriptionTest, RoundTrips) {
  auto d = ParseModelDescription(Complete());
  ASSERT_TRUE(d.ok());
  auto again = ParseModelDescription(ToMetadataProps(*d));
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->architecture, d->architecture);
  EXPECT_EQ(again->metrics, d->metrics);
  EXPECT_EQ(again->classes, d->classes);
  EXPECT_EQ(again->decision_threshold, d->decision_threshold);
}

TEST(ModelDescriptionTest, EveryRequiredKeyIsChecked) {
  for (const auto& [key, value] : Complete()) {
    if (key == "dog.width") continue;  // informational
    auto props = Complete();
    props.erase(key);
    auto d = ParseModelDescription(props);
    ASSERT_FALSE(d.ok()) << key;
    EXPECT_THAT(d.status().message(), HasSubstr("'" + key + "'"));
  }
}

TEST(ModelDescriptionTest, MalformedValuesAreNamed) {
  const std::pair<const char*, const char*> bad[] = {
      {"dog.architecture", "resnet"},
      {"dog.input_encoding", "6"},
      {"dog.input_range", "0"},
      {"dog.input_range", "nan"},
      {"dog.rows", "-3"},
      {"dog.rows", "12x"},
      {"dog.classes", "static,moving"},
      {"dog.classes", "dynamic"},
      {"dog.orientation_heads", "sin"},
      {"dog.decision_threshold", "1.5"},
      {"dog.metrics", "auc"},
      {"dog.metrics", "auc=1;auc=2"},
      {"dog.format_version", "2"},
      {"dog.discretized_8bit", "1"},
  };
  for (const auto& [key, value] : bad) {
    auto props = Complete();
    props[key] = value;
    auto d = ParseModelDescription(props);
    ASSERT_FALSE(d.ok()) << key << "=" << value;
    EXPECT_EQ(d.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(d.status().message(), HasSubstr(key));
  }
}

}  // namespace
}  // namespace dog::engine
