// Builds small ONNX models in memory for importer tests (header-only, tests only).
#ifndef DOG_TESTS_CORE_ENGINE_ONNX_BUILDER_H_
#define DOG_TESTS_CORE_ENGINE_ONNX_BUILDER_H_

#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <string>
#include <vector>

#include "onnx/onnx_pb.h"

namespace dog::engine::testing {

class OnnxBuilder {
 public:
  // An opset-`opset` model with input "input" of shape batch x c x h x w (batch symbolic) and
  // complete dog.* metadata for an h x w grid at stride 1 with two classes.
  OnnxBuilder(int c, int h, int w, int opset = 13) {
    model_.set_ir_version(8);
    auto* op = model_.add_opset_import();
    op->set_domain("");
    op->set_version(opset);
    auto* in = model_.mutable_graph()->add_input();
    in->set_name("input");
    auto* t = in->mutable_type()->mutable_tensor_type();
    t->set_elem_type(onnx::TensorProto::FLOAT);
    t->mutable_shape()->add_dim()->set_dim_param("batch");
    for (int d : {c, h, w}) t->mutable_shape()->add_dim()->set_dim_value(d);
    SetMeta("dog.format_version", "1");
    SetMeta("dog.architecture", "vgg_fcn32s");
    SetMeta("dog.input_encoding", "1");
    SetMeta("dog.input_range", "10");
    SetMeta("dog.discretized_8bit", "true");
    SetMeta("dog.rows", std::to_string(h));
    SetMeta("dog.cols", std::to_string(w));
    SetMeta("dog.stride", "1");
    SetMeta("dog.classes", "static,dynamic");
    SetMeta("dog.orientation_heads", "none");
    SetMeta("dog.decision_threshold", "0.5");
    SetMeta("dog.training_data", "test");
    SetMeta("dog.metrics", "");
  }

  void SetMeta(const std::string& key, const std::string& value) {
    for (auto& p : *model_.mutable_metadata_props()) {
      if (p.key() == key) {
        p.set_value(value);
        return;
      }
    }
    auto* p = model_.add_metadata_props();
    p->set_key(key);
    p->set_value(value);
  }
  void EraseMeta(const std::string& key) {
    auto* props = model_.mutable_metadata_props();
    for (int i = 0; i < props->size(); ++i) {
      if (props->Get(i).key() == key) {
        props->DeleteSubrange(i, 1);
        return;
      }
    }
  }

  void Init(const std::string& name, std::vector<int64_t> dims, const std::vector<float>& v) {
    auto* t = model_.mutable_graph()->add_initializer();
    t->set_name(name);
    t->set_data_type(onnx::TensorProto::FLOAT);
    for (auto d : dims) t->add_dims(d);
    t->set_raw_data(std::string(reinterpret_cast<const char*>(v.data()), v.size() * 4));
  }
  void InitFp16(const std::string& name, std::vector<int64_t> dims,
                const std::vector<uint16_t>& bits) {
    auto* t = model_.mutable_graph()->add_initializer();
    t->set_name(name);
    t->set_data_type(onnx::TensorProto::FLOAT16);
    for (auto d : dims) t->add_dims(d);
    t->set_raw_data(std::string(reinterpret_cast<const char*>(bits.data()), bits.size() * 2));
  }
  void InitInt64(const std::string& name, const std::vector<int64_t>& v) {
    auto* t = model_.mutable_graph()->add_initializer();
    t->set_name(name);
    t->set_data_type(onnx::TensorProto::INT64);
    t->add_dims(static_cast<int64_t>(v.size()));
    for (auto x : v) t->add_int64_data(x);
  }

  onnx::NodeProto& Node(const std::string& op, const std::string& name,
                        std::initializer_list<std::string> inputs,
                        std::initializer_list<std::string> outputs) {
    auto* n = model_.mutable_graph()->add_node();
    n->set_op_type(op);
    n->set_name(name);
    for (const auto& i : inputs) n->add_input(i);
    for (const auto& o : outputs) n->add_output(o);
    return *n;
  }
  static void Ints(onnx::NodeProto& n, const std::string& name, std::vector<int64_t> v) {
    auto* a = n.add_attribute();
    a->set_name(name);
    a->set_type(onnx::AttributeProto::INTS);
    for (auto x : v) a->add_ints(x);
  }
  static void Int(onnx::NodeProto& n, const std::string& name, int64_t v) {
    auto* a = n.add_attribute();
    a->set_name(name);
    a->set_type(onnx::AttributeProto::INT);
    a->set_i(v);
  }

  void Output(const std::string& name) { model_.mutable_graph()->add_output()->set_name(name); }

  std::string Bytes() const { return model_.SerializeAsString(); }
  onnx::ModelProto& model() { return model_; }

 private:
  onnx::ModelProto model_;
};

}  // namespace dog::engine::testing

#endif  // DOG_TESTS_CORE_ENGINE_ONNX_BUILDER_H_
