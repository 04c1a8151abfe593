// An in-process test double of dog.v1.DogInference for client tests (not a server
// implementation: it only echoes).
#ifndef DOG_TESTS_CLIENT_ECHO_SERVER_H_
#define DOG_TESTS_CLIENT_ECHO_SERVER_H_

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>

#include "dog/v1/inference.grpc.pb.h"
#include "grpcpp/server.h"
#include "grpcpp/server_builder.h"

namespace dog::testing {

// Answers each RPC with its own task, echoes the frame index, remembers the last
// "authorization" header, and fails frames whose index is 13 with INVALID_ARGUMENT.
// Segment sleeps `segment_delay` first (for deadline tests).
class EchoService final : public v1::DogInference::Service {
 public:
  std::chrono::milliseconds segment_delay{0};
  std::atomic<int> calls{0};

  std::string last_authorization() {
    std::lock_guard lock(mu_);
    return authorization_;
  }
  // The distinct client addresses ("ipv4:127.0.0.1:PORT") calls came from: one per connection.
  std::set<std::string> peers() {
    std::lock_guard lock(mu_);
    return peers_;
  }

  grpc::Status Segment(grpc::ServerContext* context, const v1::InferenceRequest* request,
                       v1::InferenceResponse* response) override {
    std::this_thread::sleep_for(segment_delay);
    return Answer(context, v1::TASK_SEGMENT, *request, response);
  }
  grpc::Status Orient(grpc::ServerContext* context, const v1::InferenceRequest* request,
                      v1::InferenceResponse* response) override {
    return Answer(context, v1::TASK_ORIENT, *request, response);
  }
  grpc::Status Baseline(grpc::ServerContext* context, const v1::InferenceRequest* request,
                        v1::InferenceResponse* response) override {
    return Answer(context, v1::TASK_BASELINE, *request, response);
  }
  grpc::Status ListModels(grpc::ServerContext* context, const v1::ListModelsRequest*,
                          v1::ListModelsResponse* response) override {
    Remember(context);
    response->set_default_model("nuss_baseline");
    response->add_models()->set_name("nuss_baseline");
    return grpc::Status::OK;
  }
  grpc::Status GetModelInfo(grpc::ServerContext* context, const v1::GetModelInfoRequest* request,
                            v1::ModelInfo* response) override {
    Remember(context);
    if (request->name() != "nuss_baseline") {
      return grpc::Status(grpc::StatusCode::NOT_FOUND, "unknown model '" + request->name() + "'");
    }
    response->set_name(request->name());
    response->set_version(request->version().empty() ? "1" : request->version());
    return grpc::Status::OK;
  }
  grpc::Status Stream(
      grpc::ServerContext* context,
      grpc::ServerReaderWriter<v1::StreamResponse, v1::StreamRequest>* stream) override {
    Remember(context);
    v1::StreamRequest request;
    while (stream->Read(&request)) {
      v1::StreamResponse response;
      response.set_sequence(request.sequence());
      if (request.request().grid().frame_index() == 13) {
        response.mutable_status()->set_code(grpc::StatusCode::INVALID_ARGUMENT);
        response.mutable_status()->set_message("unlucky frame");
      } else {
        response.mutable_response()->set_task(request.task());
        response.mutable_response()->set_frame_index(request.request().grid().frame_index());
      }
      if (!stream->Write(response)) break;
    }
    return grpc::Status::OK;
  }

 private:
  void Remember(grpc::ServerContext* context) {
    ++calls;
    std::lock_guard lock(mu_);
    peers_.insert(context->peer());
    authorization_.clear();
    auto it = context->client_metadata().find("authorization");
    if (it != context->client_metadata().end()) {
      authorization_.assign(it->second.data(), it->second.size());
    }
  }
  grpc::Status Answer(grpc::ServerContext* context, v1::Task task,
                      const v1::InferenceRequest& request, v1::InferenceResponse* response) {
    Remember(context);
    if (request.grid().frame_index() == 13) {
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "grid.frame_index: unlucky");
    }
    response->set_task(task);
    response->set_frame_index(request.grid().frame_index());
    return grpc::Status::OK;
  }

  std::mutex mu_;
  std::string authorization_;
  std::set<std::string> peers_;
};

// An EchoService on a free loopback port, shut down on destruction.
struct TestServer {
  EchoService service;
  std::unique_ptr<grpc::Server> server;
  int port = 0;

  TestServer() {
    grpc::ServerBuilder builder;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    builder.RegisterService(&service);
    server = builder.BuildAndStart();
  }
  ~TestServer() { server->Shutdown(std::chrono::system_clock::now()); }
  std::string address() const { return "127.0.0.1:" + std::to_string(port); }
};

}  // namespace dog::testing

#endif  // DOG_TESTS_CLIENT_ECHO_SERVER_H_
