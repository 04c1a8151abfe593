// Bearer tokens on every RPC of both services (docs/reliability.md, "Security"): each of the 11
// RPCs is called with 13 kinds of authorization metadata (none, empty, malformed, near misses of
// a real token, an inference token, an admin token) through the generated stubs, so the exact
// metadata is under the test's control. Also: token rotation through a config re-read, and no
// token, grid data or client-chosen string in the server's log, its metrics or its error
// messages.
#include <chrono>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "dog/v1/admin.grpc.pb.h"
#include "dog/v1/inference.grpc.pb.h"
#include "gmock/gmock.h"
#include "grpcpp/create_channel.h"
#include "gtest/gtest.h"
#include "tests/server/model_repo.h"
#include "tests/server/server_fixture.h"

namespace dog::server::testing {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

constexpr char kInferenceToken[] = "inference-secret-7f3a";
constexpr char kAdminToken[] = "admin-secret-91bc";
constexpr char kSourceId[] = "vehicle-secret-42";

enum class Expect { kUnauthenticated, kDeniedOnAdmin, kAllowed };

struct Credential {
  const char* name;
  std::optional<std::string> authorization;  // nullopt: no metadata at all
  Expect expect;
};

std::vector<Credential> Credentials() {
  const std::string inference = kInferenceToken;
  return {
      {"no metadata", std::nullopt, Expect::kUnauthenticated},
      {"empty value", "", Expect::kUnauthenticated},
      {"scheme only", "Bearer", Expect::kUnauthenticated},
      {"scheme and space", "Bearer  ", Expect::kUnauthenticated},
      {"other scheme", "Basic aW5mZXJlbmNlLXNlY3JldA==", Expect::kUnauthenticated},
      {"token without scheme", inference, Expect::kUnauthenticated},
      {"prefix of a token", "Bearer " + inference.substr(0, inference.size() - 1),
       Expect::kUnauthenticated},
      {"token plus a character", "Bearer " + inference + "x", Expect::kUnauthenticated},
      {"token in upper case", "Bearer INFERENCE-SECRET-7F3A", Expect::kUnauthenticated},
      {"two tokens", absl::StrCat("Bearer ", kAdminToken, " ", inference),
       Expect::kUnauthenticated},
      {"inference token", "Bearer " + inference, Expect::kDeniedOnAdmin},
      {"inference token, lower-case scheme, spaces", "bearer   " + inference + "  ",
       Expect::kDeniedOnAdmin},
      {"admin token", absl::StrCat("Bearer ", kAdminToken), Expect::kAllowed},
  };
}

const std::vector<std::string>& InferenceRpcs() {
  static const std::vector<std::string> rpcs = {"Segment", "Orient",     "Baseline",
                                                "Stream",  "ListModels", "GetModelInfo"};
  return rpcs;
}
const std::vector<std::string>& AdminRpcs() {
  static const std::vector<std::string> rpcs = {"LoadModel", "UnloadModel", "ReloadModel",
                                                "ListLoaded", "ReloadConfig"};
  return rpcs;
}

class AuthMatrixTest : public ServerTest {
 protected:
  void SetUp() override {
    repo_.Add("m", "1", "vgg_fcn32s_orient");
    repo_.Write("inference.tokens", absl::StrCat("# inference clients\n", kInferenceToken, "\n"));
    repo_.Write("admin.tokens", absl::StrCat(kAdminToken, "\n"));
    // Through a config file, as dogserve runs, so that a config re-read (ReloadConfig, SIGHUP)
    // re-reads the same settings.
    repo_.Write("dogserve.yaml",
                absl::StrCat("backend: cpu\nworkers: 2\nmodels-dir: ", repo_.dir(),
                             "\ninference-token-file: ", repo_.Path("inference.tokens"),
                             "\nadmin-token-file: ", repo_.Path("admin.tokens"),
                             "\nmodels:\n  - name: m\n    max-batch: 2\n"));
    absl::StatusOr<CommandLine> cl =
        ParseCommandLine({"dogserve", "--config", repo_.Path("dogserve.yaml"), "--listen",
                          "127.0.0.1:0", "--metrics-listen", ""});
    ASSERT_TRUE(cl.ok()) << cl.status();
    absl::StatusOr<std::unique_ptr<DogServer>> s =
        DogServer::Start(cl->config, [this](const std::string& line) {
          std::lock_guard<std::mutex> lock(log_mu_);
          log_.push_back(line);
        });
    ASSERT_TRUE(s.ok()) << s.status();
    server_ = *std::move(s);
    auto channel = grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials());
    inference_ = v1::DogInference::NewStub(channel);
    admin_ = v1::DogAdmin::NewStub(channel);
    Grid grid = FixtureGrid(1);
    grid.source_id = kSourceId;
    *request_.mutable_grid() = RequestFor(grid).grid();
  }

  // The call's status; for Stream, the call's status or else the one frame's in-band status.
  grpc::Status Call(const std::string& rpc, const std::optional<std::string>& authorization) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
    if (authorization.has_value()) context.AddMetadata("authorization", *authorization);
    v1::InferenceResponse response;
    if (rpc == "Segment") return inference_->Segment(&context, request_, &response);
    if (rpc == "Orient") return inference_->Orient(&context, request_, &response);
    if (rpc == "Baseline") return inference_->Baseline(&context, request_, &response);
    if (rpc == "Stream") {
      auto stream = inference_->Stream(&context);
      v1::StreamRequest frame;
      frame.set_sequence(1);
      frame.set_task(v1::TASK_BASELINE);
      *frame.mutable_request() = request_;
      stream->Write(frame);
      stream->WritesDone();
      v1::StreamResponse answer;
      const bool got = stream->Read(&answer);
      while (stream->Read(&answer)) {
      }
      grpc::Status status = stream->Finish();
      if (!status.ok()) return status;
      if (!got) return grpc::Status(grpc::StatusCode::INTERNAL, "stream: no answer");
      return grpc::Status(static_cast<grpc::StatusCode>(answer.status().code()),
                          answer.status().message());
    }
    if (rpc == "ListModels") {
      v1::ListModelsResponse r;
      return inference_->ListModels(&context, v1::ListModelsRequest(), &r);
    }
    if (rpc == "GetModelInfo") {
      v1::GetModelInfoRequest r;
      r.set_name("m");
      v1::ModelInfo info;
      return inference_->GetModelInfo(&context, r, &info);
    }
    if (rpc == "LoadModel") {
      v1::LoadModelRequest r;
      r.set_name("not_in_the_repository");  // passes auth, then NOT_FOUND: no side effect
      v1::ModelStatus s;
      return admin_->LoadModel(&context, r, &s);
    }
    if (rpc == "UnloadModel") {
      v1::UnloadModelRequest r;
      r.set_name("not_loaded");
      v1::UnloadModelResponse s;
      return admin_->UnloadModel(&context, r, &s);
    }
    if (rpc == "ReloadModel") {
      v1::ReloadModelRequest r;
      r.set_name("m");
      v1::ReloadModelResponse s;
      return admin_->ReloadModel(&context, r, &s);
    }
    if (rpc == "ListLoaded") {
      v1::ListLoadedResponse s;
      return admin_->ListLoaded(&context, v1::ListLoadedRequest(), &s);
    }
    if (rpc == "ReloadConfig") {
      v1::ListLoadedResponse s;
      return admin_->ReloadConfig(&context, v1::ReloadConfigRequest(), &s);
    }
    ADD_FAILURE() << "unknown rpc " << rpc;
    return grpc::Status(grpc::StatusCode::INTERNAL, "");
  }

  std::string Log() {
    std::lock_guard<std::mutex> lock(log_mu_);
    return absl::StrJoin(log_, "\n");
  }

  ModelRepo repo_;
  std::unique_ptr<v1::DogInference::Stub> inference_;
  std::unique_ptr<v1::DogAdmin::Stub> admin_;
  v1::InferenceRequest request_;
  std::mutex log_mu_;
  std::vector<std::string> log_;
};

// What an authorised call returns (the call itself, past authentication).
grpc::StatusCode AuthorisedCode(const std::string& rpc) {
  if (rpc == "LoadModel" || rpc == "UnloadModel") return grpc::StatusCode::NOT_FOUND;
  return grpc::StatusCode::OK;
}

TEST_F(AuthMatrixTest, EveryRpcChecksTheTokenAndAdminNeedsAnAdminToken) {
  int refused = 0;
  int cases = 0;
  std::vector<std::string> messages;
  for (const Credential& credential : Credentials()) {
    for (const std::string& rpc : InferenceRpcs()) {
      SCOPED_TRACE(absl::StrCat(rpc, " with ", credential.name));
      const grpc::Status s = Call(rpc, credential.authorization);
      ++cases;
      if (credential.expect == Expect::kUnauthenticated) {
        EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAUTHENTICATED) << s.error_message();
        ++refused;
        messages.push_back(s.error_message());
      } else {
        EXPECT_EQ(s.error_code(), AuthorisedCode(rpc)) << s.error_message();
      }
    }
    for (const std::string& rpc : AdminRpcs()) {
      SCOPED_TRACE(absl::StrCat(rpc, " with ", credential.name));
      const grpc::Status s = Call(rpc, credential.authorization);
      ++cases;
      switch (credential.expect) {
        case Expect::kUnauthenticated:
          EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAUTHENTICATED) << s.error_message();
          ++refused;
          break;
        case Expect::kDeniedOnAdmin:
          EXPECT_EQ(s.error_code(), grpc::StatusCode::PERMISSION_DENIED) << s.error_message();
          EXPECT_EQ(s.error_message(), "this token may call DogInference but not DogAdmin");
          ++refused;
          break;
        case Expect::kAllowed:
          EXPECT_EQ(s.error_code(), AuthorisedCode(rpc)) << s.error_message();
          break;
      }
      messages.push_back(s.error_message());
    }
  }
  EXPECT_EQ(cases, 13 * 11);
  EXPECT_EQ(refused, 10 * 11 + 2 * 5);
  // Every refusal is counted, and no message echoes what the client presented.
  EXPECT_THAT(
      server().metrics().SerializeText(),
      HasSubstr(absl::StrCat("dog_rejected_requests_total{reason=\"unauthenticated\"} ", refused)));
  for (const std::string& m : messages) {
    EXPECT_THAT(m, Not(HasSubstr("secret"))) << m;
    EXPECT_THAT(m, Not(HasSubstr("aW5m"))) << m;
  }
}

TEST_F(AuthMatrixTest, RotatedTokensApplyAfterAConfigReread) {
  const std::string old_token = absl::StrCat("Bearer ", kInferenceToken);
  ASSERT_TRUE(Call("Baseline", old_token).ok());
  repo_.Write("inference.tokens", "rotated-token-5d2e\n");
  ASSERT_TRUE(server().ReloadConfig().ok());  // SIGHUP's path
  EXPECT_EQ(Call("Baseline", old_token).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(Call("Baseline", std::string("Bearer rotated-token-5d2e")).ok());
  // A token file that became unreadable keeps the running tokens (and names only the key).
  repo_.Write("inference.tokens", "# all commented out\n");
  EXPECT_FALSE(server().ReloadConfig().ok());
  EXPECT_TRUE(Call("Baseline", std::string("Bearer rotated-token-5d2e")).ok());
  EXPECT_THAT(Log(), HasSubstr("config reload failed, keeping the running config"));
  EXPECT_THAT(Log(), Not(HasSubstr("rotated-token-5d2e")));
}

TEST_F(AuthMatrixTest, NoTokenGridDataOrClientStringInLogsMetricsOrMessages) {
  const std::string inference = absl::StrCat("Bearer ", kInferenceToken);
  const std::string admin = absl::StrCat("Bearer ", kAdminToken);
  // A mix of what a server sees: good and refused calls, bad grids, unknown models chosen by
  // the client, admin operations that log, a failed model load, a config re-read.
  ASSERT_TRUE(Call("Segment", inference).ok());
  EXPECT_FALSE(Call("Segment", std::string("Bearer wrong-secret-e61f")).ok());
  v1::InferenceRequest saved = request_;
  request_.mutable_grid()->mutable_vel_x()->set_data("0123");
  EXPECT_EQ(Call("Baseline", inference).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  request_ = saved;
  request_.set_model_name("client-chosen-model-name");
  EXPECT_EQ(Call("Segment", inference).error_code(), grpc::StatusCode::NOT_FOUND);
  request_ = saved;
  repo_.AddCorrupt("broken", "1");
  {
    grpc::ClientContext context;
    context.AddMetadata("authorization", admin);
    v1::LoadModelRequest r;
    r.set_name("broken");
    v1::ModelStatus s;
    EXPECT_EQ(admin_->LoadModel(&context, r, &s).error_code(),
              grpc::StatusCode::FAILED_PRECONDITION);
  }
  EXPECT_TRUE(Call("ReloadModel", admin).ok());
  EXPECT_TRUE(Call("ReloadConfig", admin).ok());

  const std::string log = Log();
  EXPECT_THAT(log, HasSubstr("model \"broken\" version \"1\" is not served"));  // it does log
  const std::string metrics = server().metrics().SerializeText();
  for (const std::string& secret :
       {std::string(kInferenceToken), std::string(kAdminToken), std::string("wrong-secret"),
        std::string(kSourceId), std::string("client-chosen-model-name")}) {
    EXPECT_THAT(log, Not(HasSubstr(secret))) << log;
    EXPECT_THAT(metrics, Not(HasSubstr(secret)));
  }
}

}  // namespace
}  // namespace dog::server::testing
