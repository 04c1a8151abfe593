// Model lifecycle: DogAdmin load / unload / reload, reload under load without a failed request,
// failed and missing models reported while the others serve, config re-reads (SIGHUP's path),
// model-scan and the default model; health names follow.
#include <atomic>
#include <chrono>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "client/admin_client.h"
#include "gmock/gmock.h"
#include "grpcpp/create_channel.h"
#include "gtest/gtest.h"
#include "tests/server/grpc_probe.h"
#include "tests/server/model_repo.h"
#include "tests/server/server_fixture.h"

namespace dog::server::testing {
namespace {

using ::testing::HasSubstr;

class LifecycleTest : public ServerTest {
 protected:
  void Start(ServerConfig config) {
    absl::StatusOr<std::unique_ptr<DogServer>> server =
        DogServer::Start(config, [this](const std::string& line) {
          std::lock_guard<std::mutex> lock(log_mu_);
          log_.push_back(line);
        });
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = *std::move(server);
    client::ClientOptions options;
    options.deadline = std::chrono::milliseconds(20000);
    client_.emplace(*client::DogClient::Connect(server_->address(), options));
    admin_.emplace(*client_);
  }
  std::string Log() {
    std::lock_guard<std::mutex> lock(log_mu_);
    std::string all;
    for (const std::string& l : log_) absl::StrAppend(&all, l, "\n");
    return all;
  }
  int Health(const std::string& name) {
    auto channel = grpc::CreateChannel(server().address(), grpc::InsecureChannelCredentials());
    absl::StatusOr<int> s = HealthCheck(channel, name);
    return s.ok() ? *s : -1;
  }
  absl::StatusOr<v1::InferenceResponse> Segment(const std::string& model,
                                                const std::string& version = "") {
    v1::InferenceRequest request = RequestFor(FixtureGrid(1));
    request.set_model_name(model);
    request.set_model_version(version);
    return client().Segment(request);
  }

  ModelRepo repo_;
  std::optional<client::AdminClient> admin_;
  std::mutex log_mu_;
  std::vector<std::string> log_;
};

TEST_F(LifecycleTest, AdminLoadsUnloadsAndListsVersions) {
  repo_.Add("m", "1", "vgg_fcn32s");
  repo_.Add("m", "2", "alex_fcn32s");
  Start(CnnConfig(repo_, {}));
  // No segmentation model at all yet.
  EXPECT_EQ(Segment("m").status().code(), absl::StatusCode::kUnavailable);
  absl::StatusOr<v1::ModelStatus> loaded = admin_->LoadModel("m");
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->version(), "2");  // the newest version folder
  EXPECT_EQ(loaded->state(), v1::MODEL_STATE_READY);
  EXPECT_EQ(loaded->origin(), "admin");
  EXPECT_GT(loaded->memory_bytes(), 0);
  ASSERT_TRUE(admin_->LoadModel("m", "1").ok());
  EXPECT_EQ(Segment("m")->model_version(), "2");
  EXPECT_EQ(Segment("m", "1")->model_version(), "1");
  EXPECT_EQ(Health("m"), 1);
  EXPECT_EQ(Health("m@cpu"), 1);
  const absl::StatusOr<v1::ListLoadedResponse> list = admin_->ListLoaded();
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->models_size(), 2);

  ASSERT_TRUE(admin_->UnloadModel("m", "2").ok());
  EXPECT_EQ(Segment("m")->model_version(), "1");
  ASSERT_TRUE(admin_->UnloadModel("m").ok());
  EXPECT_EQ(Segment("m").status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(Health("m"), 2);  // NOT_SERVING
  EXPECT_EQ(Health("m@cpu"), 2);
  EXPECT_THAT(server().metrics().SerializeText(),
              ::testing::Not(HasSubstr("dog_model_memory_bytes{device=\"cpu\",model=\"m\"")));

  EXPECT_EQ(admin_->LoadModel("nope").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(admin_->LoadModel("m", "9").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(admin_->LoadModel("../etc").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(admin_->UnloadModel("nuss_baseline").status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(admin_->UnloadModel("m").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(admin_->ReloadModel("m").status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(Log(), HasSubstr("unloaded model \"m\" version \"2\""));
}

TEST_F(LifecycleTest, ReloadUnderLoadFailsNoRequest) {
  repo_.Add("m", "1", "vgg_fcn32s");
  Start(CnnConfig(repo_, {Spec("m", 2, 500)}));
  const std::string before = Segment("m")->dynamic_probability().data();
  std::atomic<bool> stop{false};
  std::atomic<int> ok{0};
  std::atomic<int> failed{0};
  std::mutex errors_mu;
  std::string errors;
  std::vector<std::thread> load;
  for (int t = 0; t < 3; ++t) {
    load.emplace_back([&] {
      while (!stop) {
        const absl::StatusOr<v1::InferenceResponse> r = Segment("m");
        if (r.ok()) {
          ++ok;
        } else {
          ++failed;
          std::lock_guard<std::mutex> lock(errors_mu);
          absl::StrAppend(&errors, r.status().ToString(), "\n");
        }
      }
    });
  }
  // Swap the weights on disk, then reload twice while the clients keep calling.
  repo_.Add("m", "1", "vgg_fcn16s");
  for (int i = 0; i < 2; ++i) {
    const int seen = ok;
    absl::StatusOr<v1::ReloadModelResponse> reloaded = admin_->ReloadModel("m", "1");
    ASSERT_TRUE(reloaded.ok()) << reloaded.status();
    ASSERT_EQ(reloaded->reloaded_size(), 1);
    while (ok < seen + 5) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  stop = true;
  for (auto& t : load) t.join();
  EXPECT_EQ(failed, 0) << errors;
  EXPECT_GT(ok, 10);
  EXPECT_NE(Segment("m")->dynamic_probability().data(), before);  // the new weights serve
  EXPECT_THAT(Log(), HasSubstr("reloaded model \"m\" version \"1\""));
}

TEST_F(LifecycleTest, FailedAndMissingModelsAreReportedWhileOthersServe) {
  repo_.Add("good", "1", "vgg_fcn32s");
  repo_.AddCorrupt("bad", "1");
  ModelSpec optional = Spec("absent_optional");
  optional.optional = true;
  Start(CnnConfig(repo_, {Spec("bad"), Spec("good"), Spec("absent_required"), optional}));
  EXPECT_TRUE(Segment("good").ok());
  EXPECT_EQ(Segment("bad").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(Segment("").value().model_name(), "good");  // the default skips failed models
  EXPECT_EQ(Health("good"), 1);
  EXPECT_EQ(Health("bad"), 2);
  EXPECT_EQ(Health("absent_required"), 2);
  const std::string log = Log();
  EXPECT_THAT(log, HasSubstr("model \"bad\" version \"1\" is not served: model \"bad\" version "
                             "\"1\" ("));
  EXPECT_THAT(log,
              HasSubstr("optional model \"absent_optional\" skipped: no <version>/model.onnx"));
  EXPECT_THAT(log, HasSubstr("model \"absent_required\" version \"\" is not served"));
  const absl::StatusOr<v1::ListLoadedResponse> list = admin_->ListLoaded();
  ASSERT_TRUE(list.ok());
  int failed = 0;
  for (const v1::ModelStatus& m : list->models()) {
    if (m.state() == v1::MODEL_STATE_FAILED) {
      ++failed;
      EXPECT_FALSE(m.message().empty());
    }
  }
  EXPECT_EQ(failed, 2);
  EXPECT_THAT(server().metrics().SerializeText(),
              HasSubstr("dog_model_loads_total{model=\"bad\",result=\"failed\"} 1"));
  // A later good copy is picked up by an admin load.
  repo_.Add("bad", "1", "alex_fcn32s");
  EXPECT_TRUE(admin_->LoadModel("bad", "1").ok());
  EXPECT_TRUE(Segment("bad").ok());
  EXPECT_EQ(Health("bad"), 1);
}

TEST_F(LifecycleTest, ConfigReloadLoadsBeforeItUnloads) {
  repo_.Add("a", "1", "vgg_fcn32s");
  repo_.Add("b", "1", "alex_fcn32s");
  const std::string path = repo_.Path("dogserve.yaml");
  auto write = [&](const std::string& models) {
    repo_.Write("dogserve.yaml",
                absl::StrCat("backend: cpu\nmodels-dir: ", repo_.dir(), "\nmodels:\n", models));
  };
  write("  - name: a\n");
  absl::StatusOr<CommandLine> cl = ParseCommandLine(
      {"dogserve", "--config", path, "--listen", "127.0.0.1:0", "--metrics-listen", ""});
  ASSERT_TRUE(cl.ok()) << cl.status();
  Start(cl->config);
  EXPECT_TRUE(Segment("a").ok());
  write("  - name: b\n    max-batch: 2\n");
  const absl::StatusOr<v1::ListLoadedResponse> reloaded = admin_->ReloadConfig();
  ASSERT_TRUE(reloaded.ok()) << reloaded.status();
  EXPECT_TRUE(Segment("b").ok());
  EXPECT_EQ(Segment("a").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(client().GetModelInfo("b")->parameters().at("max_batch"), "2");
  EXPECT_EQ(Health("a"), 2);
  // A broken file changes nothing.
  repo_.Write("dogserve.yaml", "models: [oops\n");
  EXPECT_EQ(admin_->ReloadConfig().status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(Segment("b").ok());
  EXPECT_THAT(Log(), HasSubstr("config reload failed, keeping the running config"));
  // The same path as SIGHUP.
  write("  - name: a\n  - name: b\n    max-batch: 2\n");
  ASSERT_TRUE(server().ReloadConfig().ok());
  EXPECT_TRUE(Segment("a").ok());
  EXPECT_TRUE(Segment("b").ok());
}

TEST_F(LifecycleTest, ModelScanServesEveryFolderAndDefaultModelApplies) {
  repo_.Add("x", "1", "vgg_fcn32s");
  repo_.Add("y", "4", "alex_fcn32s");
  repo_.Add("y", "10", "alex_fcn16s");
  ServerConfig config = CnnConfig(repo_, {});
  config.model_scan = true;
  config.default_model = "y";
  Start(config);
  const absl::StatusOr<v1::InferenceResponse> r = Segment("");
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->model_name(), "y");
  EXPECT_EQ(r->model_version(), "10");  // numeric order: 10 is newer than 4
  EXPECT_TRUE(Segment("x").ok());
  EXPECT_EQ(client().ListModels()->default_model(), "y");
}

}  // namespace
}  // namespace dog::server::testing
