#include "core/engine/graph.h"

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dog::engine {
namespace {

using ::testing::HasSubstr;

Graph Input(int c, int h, int w) {
  Graph g;
  g.input = g.AddValue("input");
  g.values[g.input].shape = Shape{c, h, w};
  return g;
}

Node Pool(int in, int out, int k, int s, bool ceil) {
  Node n;
  n.op = OpType::kMaxPool;
  n.name = "pool";
  n.inputs = {in};
  n.output = out;
  n.kernel = {k, k};
  n.stride = {s, s};
  n.ceil_mode = ceil;
  return n;
}

TEST(GraphTest, CeilModeFoldsIntoEndPads) {
  // AlexNet's 3x3/2 pool on 24 cells: floor gives 11, ceil gives 12 (pad 1 at the end).
  Graph g = Input(4, 24, 23);
  const int out = g.AddValue("p");
  g.nodes.push_back(Pool(g.input, out, 3, 2, true));
  g.outputs = {out};
  ASSERT_TRUE(g.Finalize().ok());
  EXPECT_EQ(g.shape(out), (Shape{4, 12, 11}));
  EXPECT_EQ(g.nodes[0].pads, (std::array<int, 4>{0, 0, 1, 0}));
  EXPECT_FALSE(g.nodes[0].ceil_mode);
  ASSERT_TRUE(g.Finalize().ok());  // idempotent
  EXPECT_EQ(g.shape(out), (Shape{4, 12, 11}));
}

TEST(GraphTest, CeilModeNeverStartsAWindowInThePadding) {
  // 2x2/2 on 5 with pad 1 each side: ceil((5 + 2 - 2) / 2) + 1 = 4, but the 4th window would
  // start at 6 >= 5 + 1, so PyTorch/ONNX give 3.
  Graph g = Input(1, 5, 5);
  const int out = g.AddValue("p");
  Node n = Pool(g.input, out, 2, 2, true);
  n.pads = {1, 1, 1, 1};
  g.nodes.push_back(n);
  g.outputs = {out};
  ASSERT_TRUE(g.Finalize().ok());
  EXPECT_EQ(g.shape(out), (Shape{1, 3, 3}));
}

TEST(GraphTest, FusesReluIntoConvUnlessTheConvOutputIsUsedTwice) {
  Graph g = Input(3, 8, 8);
  const int a = g.AddValue("a"), r = g.AddValue("r"), s = g.AddValue("s");
  Node conv;
  conv.op = OpType::kConv;
  conv.name = "conv";
  conv.inputs = {g.input};
  conv.output = a;
  conv.out_channels = 2;
  conv.weights.assign(6, 1.0f);
  Node relu;
  relu.op = OpType::kRelu;
  relu.name = "relu";
  relu.inputs = {a};
  relu.output = r;
  g.nodes = {relu, conv};  // out of order on purpose
  g.outputs = {r};
  ASSERT_TRUE(g.Finalize().ok());
  ASSERT_EQ(g.nodes.size(), 1u);
  EXPECT_EQ(g.nodes[0].activation, Activation::kRelu);
  EXPECT_EQ(g.nodes[0].output, r);

  Graph h = Input(3, 8, 8);
  const int a2 = h.AddValue("a"), r2 = h.AddValue("r"), s2 = h.AddValue("s");
  conv.inputs = {h.input};
  conv.output = a2;
  relu.inputs = {a2};
  relu.output = r2;
  Node add;
  add.op = OpType::kAdd;
  add.name = "add";
  add.inputs = {a2, r2};
  add.output = s2;
  h.nodes = {conv, relu, add};
  h.outputs = {s2};
  ASSERT_TRUE(h.Finalize().ok());
  EXPECT_EQ(h.nodes.size(), 3u);
  (void)s;
}

TEST(GraphTest, RejectsCyclesAndBadShapes) {
  Graph g = Input(3, 8, 8);
  const int a = g.AddValue("a"), b = g.AddValue("b");
  Node x;
  x.op = OpType::kRelu;
  x.name = "x";
  x.inputs = {b};
  x.output = a;
  Node y = x;
  y.name = "y";
  y.inputs = {a};
  y.output = b;
  g.nodes = {x, y};
  g.outputs = {b};
  auto s = g.Finalize();
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr("cycle"));

  Graph h = Input(3, 8, 8);
  const int p = h.AddValue("p");
  h.nodes.push_back(Pool(h.input, p, 9, 1, false));  // kernel larger than the input
  h.outputs = {p};
  s = h.Finalize();
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr("MaxPool node 'pool'"));
}

}  // namespace
}  // namespace dog::engine
