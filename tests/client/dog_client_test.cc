// The client library against an in-process test double of dog.v1.DogInference: deadlines, the
// bearer token, status mapping, task dispatch, streaming and the load-balancing option.
#include "client/dog_client.h"

#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "gtest/gtest.h"
#include "tests/client/echo_server.h"

namespace dog::client {
namespace {

using ::dog::testing::TestServer;

v1::InferenceRequest Frame(uint64_t index) {
  v1::InferenceRequest request;
  request.mutable_grid()->set_frame_index(index);
  return request;
}

TEST(DogClientTest, UnaryCallsAndTaskDispatch) {
  TestServer server;
  ASSERT_NE(server.port, 0);
  auto client = DogClient::Connect(server.address());
  ASSERT_TRUE(client.ok()) << client.status();
  ASSERT_TRUE(client->WaitForConnected(std::chrono::seconds(5)));

  auto baseline = client->Baseline(Frame(4));
  ASSERT_TRUE(baseline.ok()) << baseline.status();
  EXPECT_EQ(baseline->task(), v1::TASK_BASELINE);
  EXPECT_EQ(baseline->frame_index(), 4u);
  for (v1::Task task : {v1::TASK_SEGMENT, v1::TASK_ORIENT, v1::TASK_BASELINE}) {
    auto response = client->Run(task, Frame(1));
    ASSERT_TRUE(response.ok()) << response.status();
    EXPECT_EQ(response->task(), task);
  }
  EXPECT_EQ(client->Run(v1::TASK_UNSPECIFIED, Frame(1)).status().code(),
            absl::StatusCode::kInvalidArgument);

  auto models = client->ListModels();
  ASSERT_TRUE(models.ok());
  EXPECT_EQ(models->default_model(), "nuss_baseline");
  auto info = client->GetModelInfo("nuss_baseline");
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info->version(), "1");
  auto missing = client->GetModelInfo("nope", "2");
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(missing.status().message(), "unknown model 'nope'");
}

TEST(DogClientTest, ServerErrorsKeepCodeAndMessage) {
  TestServer server;
  auto client = DogClient::Connect(server.address());
  ASSERT_TRUE(client.ok());
  auto response = client->Baseline(Frame(13));
  EXPECT_EQ(response.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(response.status().message(), "grid.frame_index: unlucky");
}

TEST(DogClientTest, BearerTokenIsSentOnEveryCall) {
  TestServer server;
  auto with_token = DogClient::Connect(server.address(), ClientOptions{.token = "s3cret"});
  ASSERT_TRUE(with_token.ok());
  ASSERT_TRUE(with_token->Baseline(Frame(1)).ok());
  EXPECT_EQ(server.service.last_authorization(), "Bearer s3cret");
  ASSERT_TRUE(with_token->ListModels().ok());
  EXPECT_EQ(server.service.last_authorization(), "Bearer s3cret");
  auto session = with_token->OpenStream();
  ASSERT_TRUE(session.ok());
  ASSERT_TRUE((*session)->WritesDone());
  EXPECT_FALSE((*session)->Read().has_value());
  EXPECT_TRUE((*session)->Finish().ok());
  EXPECT_EQ(server.service.last_authorization(), "Bearer s3cret");

  auto without = DogClient::Connect(server.address());
  ASSERT_TRUE(without.ok());
  ASSERT_TRUE(without->Baseline(Frame(1)).ok());
  EXPECT_EQ(server.service.last_authorization(), "");
}

TEST(DogClientTest, PerCallDeadline) {
  TestServer server;
  server.service.segment_delay = std::chrono::milliseconds(500);
  auto client = DogClient::Connect(server.address(),
                                   ClientOptions{.deadline = std::chrono::milliseconds(50)});
  ASSERT_TRUE(client.ok());
  ASSERT_TRUE(client->WaitForConnected(std::chrono::seconds(5)));
  const auto start = std::chrono::steady_clock::now();
  auto slow = client->Segment(Frame(1));
  const auto took = std::chrono::steady_clock::now() - start;
  EXPECT_EQ(slow.status().code(), absl::StatusCode::kDeadlineExceeded);
  EXPECT_LT(took, std::chrono::milliseconds(400));
  EXPECT_TRUE(client->Baseline(Frame(1)).ok()) << "fast calls fit the deadline";
}

TEST(DogClientTest, StreamKeepsOrderAndPerFrameStatus) {
  TestServer server;
  auto client = DogClient::Connect(server.address());
  ASSERT_TRUE(client.ok());
  auto session = client->OpenStream();
  ASSERT_TRUE(session.ok()) << session.status();
  constexpr int kFrames = 20;
  std::thread writer([&] {
    for (int i = 0; i < kFrames; ++i) {
      v1::StreamRequest request;
      request.set_sequence(100 + i);
      request.set_task(v1::TASK_BASELINE);
      *request.mutable_request() = Frame(i);
      ASSERT_TRUE((*session)->Write(request));
    }
    (*session)->WritesDone();
  });
  int received = 0;
  while (auto response = (*session)->Read()) {
    EXPECT_EQ(response->sequence(), static_cast<uint64_t>(100 + received));
    if (received == 13) {
      EXPECT_EQ(response->status().code(), grpc::StatusCode::INVALID_ARGUMENT);
    } else {
      EXPECT_EQ(response->status().code(), 0);
      EXPECT_EQ(response->response().frame_index(), static_cast<uint64_t>(received));
    }
    ++received;
  }
  writer.join();
  EXPECT_EQ(received, kFrames);
  EXPECT_TRUE((*session)->Finish().ok());
  EXPECT_TRUE((*session)->Finish().ok()) << "Finish is idempotent";
}

TEST(DogClientTest, StreamDeadlineAndCancel) {
  TestServer server;
  auto client = DogClient::Connect(server.address());
  ASSERT_TRUE(client.ok());
  auto timed =
      client->OpenStream(std::chrono::system_clock::now() + std::chrono::milliseconds(100));
  ASSERT_TRUE(timed.ok());
  EXPECT_FALSE((*timed)->Read().has_value());  // the server waits for requests; deadline hits
  EXPECT_EQ((*timed)->Finish().code(), absl::StatusCode::kDeadlineExceeded);

  auto cancelled = client->OpenStream();
  ASSERT_TRUE(cancelled.ok());
  (*cancelled)->Cancel();
  EXPECT_FALSE((*cancelled)->Read().has_value());
  EXPECT_EQ((*cancelled)->Finish().code(), absl::StatusCode::kCancelled);
  // A session dropped while open cancels its call (no hang, no leak).
  auto dropped = client->OpenStream();
  ASSERT_TRUE(dropped.ok());
}

TEST(DogClientTest, ConnectValidatesOptions) {
  EXPECT_EQ(DogClient::Connect("").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(
      DogClient::Connect("localhost:1", ClientOptions{.deadline = std::chrono::milliseconds(0)})
          .status()
          .code(),
      absl::StatusCode::kInvalidArgument);
  ClientOptions cert_without_ca;
  cert_without_ca.client_cert_path = "c.pem";
  cert_without_ca.client_key_path = "k.pem";
  EXPECT_EQ(DogClient::Connect("localhost:1", cert_without_ca).status().code(),
            absl::StatusCode::kInvalidArgument);
  ClientOptions missing_ca;
  missing_ca.root_certs_path = "/nonexistent/ca.pem";
  auto status = DogClient::Connect("localhost:1", missing_ca).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kNotFound);
  EXPECT_NE(status.message().find("root_certs_path"), std::string::npos) << status;
}

TEST(DogClientTest, UnreachableServerIsUnavailable) {
  // Port 1 on loopback: nothing listens there.
  auto client =
      DogClient::Connect("127.0.0.1:1", ClientOptions{.deadline = std::chrono::milliseconds(2000)});
  ASSERT_TRUE(client.ok());
  EXPECT_EQ(client->Baseline(Frame(1)).status().code(), absl::StatusCode::kUnavailable);
}

// Two servers behind one target: round_robin spreads calls over both, pick_first sticks to one.
TEST(DogClientTest, LoadBalancingPolicy) {
  TestServer a, b;
  const std::string target =
      "ipv4:127.0.0.1:" + std::to_string(a.port) + ",127.0.0.1:" + std::to_string(b.port);
  auto rr = DogClient::Connect(target, ClientOptions{.lb_policy = "round_robin"});
  ASSERT_TRUE(rr.ok());
  ASSERT_TRUE(rr->WaitForConnected(std::chrono::seconds(5)));
  // round_robin connects to the addresses one by one; give the second a moment to be READY.
  for (int i = 0; i < 40 && (a.service.calls == 0 || b.service.calls == 0); ++i) {
    ASSERT_TRUE(rr->Baseline(Frame(1)).ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  EXPECT_GT(a.service.calls.load(), 0);
  EXPECT_GT(b.service.calls.load(), 0);

  TestServer c, d;
  const std::string target2 =
      "ipv4:127.0.0.1:" + std::to_string(c.port) + ",127.0.0.1:" + std::to_string(d.port);
  auto pf = DogClient::Connect(target2, ClientOptions{.lb_policy = "pick_first"});
  ASSERT_TRUE(pf.ok());
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(pf->Baseline(Frame(1)).ok());
  EXPECT_EQ(c.service.calls.load() + d.service.calls.load(), 20);
  EXPECT_TRUE(c.service.calls.load() == 0 || d.service.calls.load() == 0);
}

TEST(DogClientTest, OwnConnectionOpensAConnectionPerClient) {
  TestServer server;
  // By default gRPC lets channels to one target share a connection.
  auto shared_a = DogClient::Connect(server.address());
  auto shared_b = DogClient::Connect(server.address());
  ASSERT_TRUE(shared_a.ok() && shared_b.ok());
  ASSERT_TRUE(shared_a->Baseline(Frame(1)).ok());
  ASSERT_TRUE(shared_b->Baseline(Frame(2)).ok());
  EXPECT_EQ(server.service.peers().size(), 1u);

  TestServer other;
  std::vector<DogClient> own;
  for (int k = 0; k < 3; ++k) {
    auto c = DogClient::Connect(other.address(), ClientOptions{.own_connection = true});
    ASSERT_TRUE(c.ok()) << c.status();
    own.push_back(*std::move(c));
  }
  for (int round = 0; round < 2; ++round) {
    for (const DogClient& c : own) ASSERT_TRUE(c.Baseline(Frame(round)).ok());
  }
  EXPECT_EQ(other.service.peers().size(), 3u);
}

}  // namespace
}  // namespace dog::client
