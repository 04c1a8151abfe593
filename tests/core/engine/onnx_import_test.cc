#include "core/engine/onnx_import.h"

#include <algorithm>
#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/core/engine/npy.h"
#include "tests/core/engine/onnx_builder.h"

namespace dog::engine {
namespace {

using testing::FixturePath;
using ::testing::HasSubstr;
using testing::OnnxBuilder;

// A 2-class 1x1 conv + softmax network over a 3 x 4 x 6 input.
OnnxBuilder TinyModel() {
  OnnxBuilder b(3, 4, 6);
  std::vector<float> w(2 * 3);
  for (std::size_t i = 0; i < w.size(); ++i) w[i] = 0.1f * static_cast<float>(i) - 0.2f;
  b.Init("w", {2, 3, 1, 1}, w);
  b.Init("bias", {2}, {0.5f, -0.5f});
  b.Node("Conv", "score", {"input", "w", "bias"}, {"logits"});
  OnnxBuilder::Int(b.Node("Softmax", "prob", {"logits"}, {"scores"}), "axis", 1);
  b.Output("scores");
  return b;
}

TEST(OnnxImportTest, ImportsTinyModel) {
  auto m = ImportOnnx(TinyModel().Bytes());
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->graph.nodes.size(), 2u);
  EXPECT_TRUE(m->scores_are_probabilities);
  EXPECT_EQ(m->graph.shape(m->graph.outputs[0]), (Shape{2, 4, 6}));
  EXPECT_EQ(m->description.rows, 4);
  EXPECT_EQ(m->description.dynamic_class, 1);
  EXPECT_EQ(m->graph.nodes[0].bias, (std::vector<float>{0.5f, -0.5f}));
}

TEST(OnnxImportTest, RejectsUnsupportedOpNamingTypeAndNode) {
  OnnxBuilder b(3, 4, 6);
  b.Node("LRN", "norm1", {"input"}, {"scores"});
  b.Output("scores");
  auto m = ImportOnnx(b.Bytes());
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(m.status().message(), HasSubstr("'LRN'"));
  EXPECT_THAT(m.status().message(), HasSubstr("'norm1'"));
}

TEST(OnnxImportTest, DropoutAndIdentityAreRemoved) {
  OnnxBuilder b(3, 4, 6);
  b.Init("w", {2, 3, 1, 1}, std::vector<float>(6, 0.25f));
  b.Node("Conv", "score", {"input", "w"}, {"a"});
  b.Node("Dropout", "drop", {"a"}, {"b"});
  b.Node("Identity", "id", {"b"}, {"c"});
  OnnxBuilder::Int(b.Node("Softmax", "prob", {"c"}, {"scores"}), "axis", 1);
  b.Output("scores");
  auto m = ImportOnnx(b.Bytes());
  ASSERT_TRUE(m.ok()) << m.status();
  ASSERT_EQ(m->graph.nodes.size(), 2u);
  EXPECT_EQ(m->graph.nodes[0].op, OpType::kConv);
  EXPECT_EQ(m->graph.nodes[1].op, OpType::kSoftmax);
  EXPECT_TRUE(m->graph.nodes[0].bias.empty());
}

TEST(OnnxImportTest, DecodesFp16Initializers) {
  OnnxBuilder b(3, 4, 6);
  // 1.0, -2.0, 0.5, 65504 (max half), 2^-24 (smallest subnormal), -0.0
  b.InitFp16("w", {2, 3, 1, 1}, {0x3c00, 0xc000, 0x3800, 0x7bff, 0x0001, 0x8000});
  b.Node("Conv", "score", {"input", "w"}, {"scores"});
  b.Output("scores");
  auto m = ImportOnnx(b.Bytes());
  ASSERT_TRUE(m.ok()) << m.status();
  const auto& w = m->graph.nodes[0].weights;
  ASSERT_EQ(w.size(), 6u);
  EXPECT_EQ(w[0], 1.0f);
  EXPECT_EQ(w[1], -2.0f);
  EXPECT_EQ(w[2], 0.5f);
  EXPECT_EQ(w[3], 65504.0f);
  EXPECT_EQ(w[4], 5.9604645e-8f);
  EXPECT_TRUE(std::signbit(w[5]) && w[5] == 0.0f);
  EXPECT_FALSE(m->scores_are_probabilities);
}

TEST(OnnxImportTest, SliceWithConstantsAndNegativeEnds) {
  OnnxBuilder b(3, 4, 6);
  b.Init("w", {2, 3, 1, 1}, std::vector<float>(6, 1.0f));
  // Deconvolve to 2 x 10 x 14 (stride 2, kernel 4: (n - 1) * 2 + 4), crop 1 from each side.
  b.Init("wt", {2, 2, 4, 4}, std::vector<float>(64, 0.1f));
  b.Node("Conv", "score", {"input", "w"}, {"s"});
  auto& up = b.Node("ConvTranspose", "up", {"s", "wt"}, {"u"});
  OnnxBuilder::Ints(up, "strides", {2, 2});
  b.InitInt64("starts", {1, 1});
  b.InitInt64("ends", {-1, -1});
  b.InitInt64("axes", {2, 3});
  b.Node("Slice", "crop", {"u", "starts", "ends", "axes"}, {"c"});
  b.InitInt64("starts2", {0});
  b.InitInt64("ends2", {4});
  b.InitInt64("axes2", {-2});
  b.Node("Slice", "crop2", {"c", "starts2", "ends2", "axes2"}, {"scores"});
  b.Output("scores");
  b.SetMeta("dog.stride", "1");
  auto m = ImportOnnx(b.Bytes());
  // 8 x 12 after the first crop, then rows [0, 4): 2 x 4 x 12 -> not the input's 4 x 6.
  ASSERT_FALSE(m.ok());
  EXPECT_THAT(m.status().message(), HasSubstr("'scores' is 2 x 4 x 12"));
}

// Found by fuzz_onnx_import: an empty input name for 'starts' or 'ends' (legal ONNX for omitted
// optional inputs only) made the importer dereference a null tensor.
TEST(OnnxImportTest, SliceWithoutStartsOrEndsIsRejected) {
  for (const bool omit_starts : {true, false}) {
    OnnxBuilder b(3, 4, 6);
    b.Init("w", {2, 3, 1, 1}, std::vector<float>(6, 1.0f));
    b.Node("Conv", "score", {"input", "w"}, {"s"});
    b.InitInt64("starts", {0});
    b.InitInt64("ends", {4});
    b.Node("Slice", "crop", {"s", omit_starts ? "" : "starts", omit_starts ? "ends" : ""},
           {"scores"});
    b.Output("scores");
    auto m = ImportOnnx(b.Bytes());
    ASSERT_FALSE(m.ok());
    EXPECT_EQ(m.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(m.status().message(), HasSubstr("'starts' and 'ends' are required"));
  }
}

TEST(OnnxImportTest, MergesChainedSlices) {
  OnnxBuilder b(3, 4, 6);
  b.Init("w", {2, 3, 1, 1}, std::vector<float>(6, 1.0f));
  b.Init("wt", {2, 2, 4, 4}, std::vector<float>(64, 0.1f));
  b.Node("Conv", "score", {"input", "w"}, {"s"});
  auto& up = b.Node("ConvTranspose", "up", {"s", "wt"}, {"u"});  // 2 x 10 x 14
  OnnxBuilder::Ints(up, "strides", {2, 2});
  auto& pool = b.Node("MaxPool", "pool", {"u"}, {"p"});  // ceil((10 - 2) / 2) + 1 = 5 x 7
  OnnxBuilder::Ints(pool, "kernel_shape", {2, 2});
  OnnxBuilder::Ints(pool, "strides", {2, 2});
  OnnxBuilder::Int(pool, "ceil_mode", 1);
  b.InitInt64("st", {0});
  b.InitInt64("en", {4});
  b.InitInt64("ax", {2});
  b.Node("Slice", "rows", {"p", "st", "en", "ax"}, {"r"});
  b.InitInt64("st2", {1});
  b.InitInt64("en2", {7});
  b.InitInt64("ax2", {3});
  b.Node("Slice", "cols", {"r", "st2", "en2", "ax2"}, {"scores"});
  b.Output("scores");
  auto m = ImportOnnx(b.Bytes());
  ASSERT_TRUE(m.ok()) << m.status();
  ASSERT_EQ(m->graph.nodes.size(), 4u);
  const Node& crop = m->graph.nodes[3];
  EXPECT_EQ(crop.op, OpType::kSlice);
  EXPECT_EQ(crop.begin, (std::array<int64_t, 3>{0, 0, 1}));
  EXPECT_EQ(crop.end, (std::array<int64_t, 3>{2, 4, 7}));
}

TEST(OnnxImportTest, ErrorsNameTheMissingOrMalformedMetadataKey) {
  {
    OnnxBuilder b = TinyModel();
    b.EraseMeta("dog.input_range");
    auto m = ImportOnnx(b.Bytes());
    ASSERT_FALSE(m.ok());
    EXPECT_THAT(m.status().message(), HasSubstr("missing the key 'dog.input_range'"));
  }
  {
    OnnxBuilder b = TinyModel();
    b.SetMeta("dog.discretized_8bit", "yes");
    auto m = ImportOnnx(b.Bytes());
    ASSERT_FALSE(m.ok());
    EXPECT_THAT(m.status().message(), HasSubstr("'dog.discretized_8bit' is 'yes'"));
  }
  {
    OnnxBuilder b = TinyModel();
    b.SetMeta("dog.rows", "5");  // the input is 4 rows high
    auto m = ImportOnnx(b.Bytes());
    ASSERT_FALSE(m.ok());
    EXPECT_THAT(m.status().message(), HasSubstr("dog.rows 5"));
  }
  {
    OnnxBuilder b = TinyModel();
    b.SetMeta("dog.orientation_heads", "tanh");
    auto m = ImportOnnx(b.Bytes());
    ASSERT_FALSE(m.ok());
    EXPECT_THAT(m.status().message(), HasSubstr("no output 'sin'"));
  }
}

TEST(OnnxImportTest, RejectsOldOpsetsAndGarbage) {
  OnnxBuilder old(3, 4, 6, 11);
  auto m = ImportOnnx(old.Bytes());
  ASSERT_FALSE(m.ok());
  EXPECT_THAT(m.status().message(), HasSubstr("opset 11"));
  EXPECT_FALSE(ImportOnnx("definitely not a protobuf \xff\xff\xff").ok());
  EXPECT_FALSE(ImportOnnx("").ok());
}

TEST(OnnxImportTest, RejectsWeightsThatDoNotMatchTheInput) {
  OnnxBuilder b(3, 4, 6);
  b.Init("w", {2, 5, 1, 1}, std::vector<float>(10, 1.0f));  // expects 5 input channels
  b.Node("Conv", "score", {"input", "w"}, {"scores"});
  b.Output("scores");
  auto m = ImportOnnx(b.Bytes());
  ASSERT_FALSE(m.ok());
  EXPECT_THAT(m.status().message(), HasSubstr("Conv node 'score'"));
}

TEST(OnnxImportTest, ImportsEveryCommittedFixture) {
  const char* names[] = {"vgg_fcn32s",        "vgg_fcn16s",       "vgg_fcn8s",
                         "alex_fcn32s",       "alex_fcn16s",      "alex_fcn4s",
                         "vgg_fcn32s_orient", "vgg_fcn8s_orient", "alex_fcn4s_orient"};
  for (const char* name : names) {
    SCOPED_TRACE(name);
    auto m = ImportOnnxFile(FixturePath(std::string(name) + "/model.onnx"));
    ASSERT_TRUE(m.ok()) << m.status();
    EXPECT_TRUE(m->scores_are_probabilities);
    EXPECT_EQ(m->description.rows, 60);
    EXPECT_EQ(m->description.cols, 90);
    EXPECT_EQ(m->graph.shape(m->graph.input), (Shape{3, 64, 96}));
    const bool orient = std::string(name).find("orient") != std::string::npos;
    EXPECT_EQ(m->description.has_orientation(), orient);
    EXPECT_EQ(m->sin_output >= 0, orient);
    // Every Relu was fused into its convolution and every crop is a single Slice.
    for (const Node& n : m->graph.nodes) EXPECT_NE(n.op, OpType::kRelu) << n.name;
    EXPECT_GT(m->graph.MacsPerSample(), 0);
  }
}

}  // namespace
}  // namespace dog::engine
