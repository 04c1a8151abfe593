// Damaged model files (docs/reliability.md, "Faults"): truncated, emptied, overwritten in the
// header, and damaged on disk under a served model before a reload. A damaged file is never
// served; it is reported with a message naming the file, and every other model keeps serving —
// also the served copy of a model whose file was damaged afterwards.
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "client/admin_client.h"
#include "core/engine/onnx_import.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "onnx/onnx_pb.h"
#include "tests/server/model_repo.h"
#include "tests/server/server_fixture.h"

namespace dog::server::testing {
namespace {

using ::testing::HasSubstr;

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void WriteFile(const std::string& path, const std::string& bytes) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

std::string Fixture(const std::string& name) {
  return ReadFile(absl::StrCat("tests/fixtures/models/", name, "/model.onnx"));
}

// End offsets of the top-level fields of a serialized protobuf message (wire format walk).
std::vector<std::size_t> TopLevelFieldEnds(const std::string& bytes) {
  std::vector<std::size_t> ends;
  std::size_t pos = 0;
  auto varint = [&]() {
    uint64_t v = 0;
    for (int shift = 0; pos < bytes.size() && shift < 64; shift += 7) {
      const auto b = static_cast<uint8_t>(bytes[pos++]);
      v |= static_cast<uint64_t>(b & 0x7f) << shift;
      if ((b & 0x80) == 0) break;
    }
    return v;
  };
  while (pos < bytes.size()) {
    const uint64_t key = varint();
    switch (key & 7) {
      case 0:
        varint();
        break;
      case 1:
        pos += 8;
        break;
      case 2:
        pos += varint();
        break;
      case 5:
        pos += 4;
        break;
      default:
        ADD_FAILURE() << "unexpected wire type at " << pos;
        return ends;
    }
    ends.push_back(pos);
  }
  return ends;
}

// Every cut of a model file is rejected with a message, except cuts exactly at a top-level field
// boundary after everything the importer requires: ONNX has no checksum, and such a file is a
// complete model without its trailing optional metadata (it computes the same network).
TEST(ModelDamageTest, TruncatedModelFilesAreRejectedUnlessOnlyOptionalMetadataIsMissing) {
  const std::string model = Fixture("alex_fcn4s");
  ASSERT_GT(model.size(), 10000u);
  const absl::StatusOr<engine::ImportedModel> whole = engine::ImportOnnx(model);
  ASSERT_TRUE(whole.ok()) << whole.status();
  const std::vector<std::size_t> ends = TopLevelFieldEnds(model);
  ASSERT_EQ(ends.back(), model.size());
  std::set<std::size_t> cuts;
  for (std::size_t n = 0; n < 512; ++n) cuts.insert(n);                // the header
  for (std::size_t n = 0; n < model.size(); n += 101) cuts.insert(n);  // the graph, sampled
  for (std::size_t n = model.size() - 2048; n < model.size(); ++n) cuts.insert(n);  // metadata
  for (std::size_t end : ends) {
    if (end < model.size()) cuts.insert(end);
  }
  int rejected = 0;
  std::vector<std::size_t> accepted;
  for (std::size_t n : cuts) {
    const absl::StatusOr<engine::ImportedModel> m = engine::ImportOnnx(model.substr(0, n));
    if (m.ok()) {
      accepted.push_back(n);
      EXPECT_EQ(m->graph.nodes.size(), whole->graph.nodes.size()) << "cut at " << n;
    } else {
      ++rejected;
      EXPECT_EQ(m.status().code(), absl::StatusCode::kInvalidArgument);
      EXPECT_FALSE(m.status().message().empty()) << "cut at " << n;
    }
  }
  const std::set<std::size_t> boundaries(ends.begin(), ends.end());
  for (std::size_t n : accepted) {
    EXPECT_TRUE(boundaries.count(n) == 1)
        << "a cut inside a field at byte " << n << " of " << model.size() << " was accepted";
  }
  EXPECT_LE(accepted.size(), 2u) << "more than the two optional metadata entries were droppable";
  EXPECT_GT(rejected, 3000);
  RecordProperty("cuts", static_cast<int>(cuts.size()));
  RecordProperty("accepted", static_cast<int>(accepted.size()));
}

// Non-finite weights (a damaged file, a broken export) are refused at import, naming the
// initializer: the network would otherwise answer nan for whole regions of every frame.
TEST(ModelDamageTest, NonFiniteWeightsAreRejectedNamingTheInitializer) {
  onnx::ModelProto model;
  ASSERT_TRUE(model.ParseFromString(Fixture("alex_fcn4s")));
  int tried = 0;
  for (const float bad :
       {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
        -std::numeric_limits<float>::infinity()}) {
    for (int i = 0; i < model.graph().initializer_size(); ++i) {
      onnx::ModelProto copy = model;
      onnx::TensorProto* t = copy.mutable_graph()->mutable_initializer(i);
      if (t->data_type() != onnx::TensorProto::FLOAT || t->raw_data().size() < 8) continue;
      std::string raw = t->raw_data();
      std::memcpy(raw.data() + 4, &bad, sizeof(bad));  // the second value
      t->set_raw_data(raw);
      const absl::StatusOr<engine::ImportedModel> m = engine::ImportOnnx(copy.SerializeAsString());
      ASSERT_FALSE(m.ok()) << "initializer " << t->name() << " with " << bad << " was accepted";
      EXPECT_THAT(std::string(m.status().message()),
                  HasSubstr(absl::StrCat("initializer '", t->name(), "': value 1 is not finite")));
      ++tried;
    }
  }
  EXPECT_GE(tried, 6);
  RecordProperty("initializers_damaged", tried);
}

class DamagedRepoTest : public ServerTest {
 protected:
  void Start(ServerConfig config) {
    absl::StatusOr<std::unique_ptr<DogServer>> s = DogServer::Start(config);
    ASSERT_TRUE(s.ok()) << s.status();
    server_ = *std::move(s);
    client::ClientOptions options;
    options.deadline = std::chrono::milliseconds(20000);
    client_.emplace(*client::DogClient::Connect(server_->address(), options));
    admin_.emplace(*client_);
  }
  absl::StatusOr<v1::InferenceResponse> Segment(const std::string& model) {
    v1::InferenceRequest request = RequestFor(FixtureGrid(1));
    request.set_model_name(model);
    return client().Segment(request);
  }
  std::string ModelPath(const std::string& name) {
    return repo_.Path(absl::StrCat(name, "/1/model.onnx"));
  }
  ModelRepo repo_;
  std::optional<client::AdminClient> admin_;
};

TEST_F(DamagedRepoTest, DamagedFilesAreReportedNamingTheFileWhileOthersServe) {
  const std::string good = Fixture("vgg_fcn32s");
  repo_.Add("good", "1", "vgg_fcn32s");
  WriteFile(ModelPath("half"), good.substr(0, good.size() / 2));
  WriteFile(ModelPath("empty"), "");
  std::string header = good;
  for (int i = 0; i < 64; ++i) header[i] = static_cast<char>(header[i] ^ 0xff);
  WriteFile(ModelPath("header"), header);
  std::filesystem::create_directories(ModelPath("dir"));  // model.onnx is a directory
  const std::vector<std::string> damaged = {"half", "empty", "header", "dir"};
  std::vector<ModelSpec> specs = {Spec("good")};
  for (const std::string& name : damaged) specs.push_back(Spec(name));
  Start(CnnConfig(repo_, specs));

  const absl::StatusOr<v1::InferenceResponse> served = Segment("good");
  ASSERT_TRUE(served.ok()) << served.status();
  const absl::StatusOr<v1::ListLoadedResponse> list = admin_->ListLoaded();
  ASSERT_TRUE(list.ok());
  for (const std::string& name : damaged) {
    SCOPED_TRACE(name);
    EXPECT_EQ(Segment(name).status().code(), absl::StatusCode::kNotFound);
    bool found = false;
    for (const v1::ModelStatus& m : list->models()) {
      if (m.name() != name) continue;
      found = true;
      EXPECT_EQ(m.state(), v1::MODEL_STATE_FAILED);
      EXPECT_THAT(m.message(),
                  HasSubstr(name == "dir" ? std::string("no <version>/model.onnx under \"dir\"")
                                          : ModelPath(name)));
      EXPECT_THAT(m.message(), HasSubstr(name == "empty" ? "model file is empty (0 bytes)"
                                         : name == "dir" ? "model.onnx"
                                                         : "model file is not a valid ONNX"));
    }
    EXPECT_TRUE(found);
    EXPECT_THAT(
        server().metrics().SerializeText(),
        HasSubstr(absl::StrCat("dog_model_loads_total{model=\"", name, "\",result=\"failed\"} 1")));
  }
  EXPECT_EQ(Segment("good")->dynamic_probability().data(), served->dynamic_probability().data());
}

TEST_F(DamagedRepoTest, AFileDamagedUnderAServedModelFailsItsReloadAndTheServedCopyStays) {
  repo_.Add("m", "1", "vgg_fcn32s");
  repo_.Add("other", "1", "alex_fcn32s");
  const std::string path = repo_.Path("dogserve.yaml");
  repo_.Write("dogserve.yaml", absl::StrCat("backend: cpu\nmodels-dir: ", repo_.dir(),
                                            "\nmodels:\n  - name: m\n  - name: other\n"));
  absl::StatusOr<CommandLine> cl = ParseCommandLine(
      {"dogserve", "--config", path, "--listen", "127.0.0.1:0", "--metrics-listen", ""});
  ASSERT_TRUE(cl.ok()) << cl.status();
  Start(cl->config);
  const std::string before = Segment("m")->dynamic_probability().data();

  const std::string bytes = ReadFile(ModelPath("m"));
  WriteFile(ModelPath("m"), bytes.substr(0, bytes.size() / 3));  // e.g. an interrupted copy
  const absl::StatusOr<v1::ReloadModelResponse> reload = admin_->ReloadModel("m", "1");
  EXPECT_EQ(reload.status().code(), absl::StatusCode::kFailedPrecondition) << reload.status();
  EXPECT_THAT(std::string(reload.status().message()), HasSubstr(ModelPath("m")));
  EXPECT_EQ(Segment("m")->dynamic_probability().data(), before);
  // A config re-read (SIGHUP) sees the changed file, fails to reload it, and keeps serving.
  EXPECT_TRUE(server().ReloadConfig().ok());
  EXPECT_EQ(Segment("m")->dynamic_probability().data(), before);
  EXPECT_TRUE(Segment("other").ok());
  // Once the file is whole again, a reload picks it up.
  WriteFile(ModelPath("m"), bytes);
  EXPECT_TRUE(admin_->ReloadModel("m", "1").ok());
  EXPECT_EQ(Segment("m")->dynamic_probability().data(), before);
}

}  // namespace
}  // namespace dog::server::testing
