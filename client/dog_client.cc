// Implementation of the dog.v1.DogInference client (see dog_client.h for the contracts).
#include "client/dog_client.h"

#include <fstream>
#include <sstream>
#include <utility>

#include "absl/strings/str_cat.h"
#include "grpcpp/create_channel.h"
#include "grpcpp/security/credentials.h"
#include "grpcpp/support/channel_arguments.h"

namespace dog::client {
namespace {

// Reads a whole PEM file; `what` names the option in errors.
absl::StatusOr<std::string> ReadPem(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return absl::NotFoundError(absl::StrCat(what, ": cannot open '", path, "'"));
  }
  std::ostringstream contents;
  contents << in.rdbuf();
  if (!in.good() && !in.eof()) {
    return absl::DataLossError(absl::StrCat(what, ": cannot read '", path, "'"));
  }
  return contents.str();
}

absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> MakeCredentials(
    const ClientOptions& options) {
  if (options.root_certs_path.empty()) {
    if (!options.client_cert_path.empty() || !options.client_key_path.empty()) {
      return absl::InvalidArgumentError(
          "client_cert_path/client_key_path need root_certs_path (TLS) to be set");
    }
    return grpc::InsecureChannelCredentials();
  }
  if (options.client_cert_path.empty() != options.client_key_path.empty()) {
    return absl::InvalidArgumentError(
        "client_cert_path and client_key_path must be given together (mTLS)");
  }
  grpc::SslCredentialsOptions ssl;
  auto roots = ReadPem(options.root_certs_path, "root_certs_path");
  if (!roots.ok()) return roots.status();
  ssl.pem_root_certs = *std::move(roots);
  if (!options.client_cert_path.empty()) {
    auto cert = ReadPem(options.client_cert_path, "client_cert_path");
    if (!cert.ok()) return cert.status();
    auto key = ReadPem(options.client_key_path, "client_key_path");
    if (!key.ok()) return key.status();
    ssl.pem_cert_chain = *std::move(cert);
    ssl.pem_private_key = *std::move(key);
  }
  return grpc::SslCredentials(ssl);
}

}  // namespace

absl::Status FromGrpc(const grpc::Status& status) {
  if (status.ok()) return absl::OkStatus();
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()), status.error_message());
}

absl::StatusOr<DogClient> DogClient::Connect(const std::string& target, ClientOptions options) {
  if (target.empty()) return absl::InvalidArgumentError("target: empty server address");
  if (options.deadline.count() <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("deadline: must be > 0 ms, got ", options.deadline.count()));
  }
  if (options.max_receive_bytes <= 0 || options.max_send_bytes <= 0) {
    return absl::InvalidArgumentError("max_receive_bytes/max_send_bytes: must be > 0");
  }
  auto credentials = MakeCredentials(options);
  if (!credentials.ok()) return credentials.status();

  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(options.max_receive_bytes);
  args.SetMaxSendMessageSize(options.max_send_bytes);
  if (!options.lb_policy.empty()) {
    // The channel argument ("grpc.lb_policy_name") and the default service config name the same
    // policy, so it applies whether or not the resolver returns a service config of its own.
    // Client-side health checking (grpc.health.v1 Watch of the server's "" name; round_robin
    // uses it, pick_first ignores it): a server going NOT_SERVING on SIGTERM stops getting new
    // calls during its shutdown-grace-s, before it refuses them. A server without the health
    // service counts as healthy.
    args.SetLoadBalancingPolicyName(options.lb_policy);
    args.SetServiceConfigJSON(absl::StrCat(R"({"loadBalancingConfig":[{")", options.lb_policy,
                                           R"(":{}}],"healthCheckConfig":{"serviceName":""}})"));
  }
  if (options.own_connection) args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  auto channel = grpc::CreateCustomChannel(target, *credentials, args);
  if (channel == nullptr) {
    return absl::InternalError(absl::StrCat("cannot create a channel to '", target, "'"));
  }
  return DogClient(std::move(channel), std::move(options));
}

DogClient::DogClient(std::shared_ptr<grpc::Channel> channel, ClientOptions options)
    : channel_(std::move(channel)),
      stub_(v1::DogInference::NewStub(channel_)),
      options_(std::move(options)) {}

void DogClient::Prepare(grpc::ClientContext* context) const {
  context->set_deadline(std::chrono::system_clock::now() + options_.deadline);
  if (!options_.token.empty()) {
    context->AddMetadata("authorization", absl::StrCat("Bearer ", options_.token));
  }
}

absl::StatusOr<v1::InferenceResponse> DogClient::Segment(
    const v1::InferenceRequest& request) const {
  grpc::ClientContext context;
  Prepare(&context);
  v1::InferenceResponse response;
  grpc::Status status = stub_->Segment(&context, request, &response);
  if (!status.ok()) return FromGrpc(status);
  return response;
}

absl::StatusOr<v1::InferenceResponse> DogClient::Orient(const v1::InferenceRequest& request) const {
  grpc::ClientContext context;
  Prepare(&context);
  v1::InferenceResponse response;
  grpc::Status status = stub_->Orient(&context, request, &response);
  if (!status.ok()) return FromGrpc(status);
  return response;
}

absl::StatusOr<v1::InferenceResponse> DogClient::Baseline(
    const v1::InferenceRequest& request) const {
  grpc::ClientContext context;
  Prepare(&context);
  v1::InferenceResponse response;
  grpc::Status status = stub_->Baseline(&context, request, &response);
  if (!status.ok()) return FromGrpc(status);
  return response;
}

absl::StatusOr<v1::InferenceResponse> DogClient::Run(v1::Task task,
                                                     const v1::InferenceRequest& request) const {
  switch (task) {
    case v1::TASK_SEGMENT:
      return Segment(request);
    case v1::TASK_ORIENT:
      return Orient(request);
    case v1::TASK_BASELINE:
      return Baseline(request);
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("task: expected TASK_SEGMENT, TASK_ORIENT or TASK_BASELINE, got ",
                       static_cast<int>(task)));
  }
}

absl::StatusOr<v1::ListModelsResponse> DogClient::ListModels() const {
  grpc::ClientContext context;
  Prepare(&context);
  v1::ListModelsResponse response;
  grpc::Status status = stub_->ListModels(&context, v1::ListModelsRequest(), &response);
  if (!status.ok()) return FromGrpc(status);
  return response;
}

absl::Status DogClient::RegisterSharedMemory(const std::string& name, const std::string& path,
                                             uint64_t byte_size) const {
  grpc::ClientContext context;
  Prepare(&context);
  v1::RegisterSharedMemoryRequest request;
  request.set_name(name);
  request.set_path(path);
  request.set_byte_size(byte_size);
  v1::RegisterSharedMemoryResponse response;
  return FromGrpc(stub_->RegisterSharedMemory(&context, request, &response));
}

absl::Status DogClient::UnregisterSharedMemory(const std::string& name) const {
  grpc::ClientContext context;
  Prepare(&context);
  v1::UnregisterSharedMemoryRequest request;
  request.set_name(name);
  v1::UnregisterSharedMemoryResponse response;
  return FromGrpc(stub_->UnregisterSharedMemory(&context, request, &response));
}

absl::StatusOr<v1::ModelInfo> DogClient::GetModelInfo(const std::string& name,
                                                      const std::string& version) const {
  grpc::ClientContext context;
  Prepare(&context);
  v1::GetModelInfoRequest request;
  request.set_name(name);
  request.set_version(version);
  v1::ModelInfo response;
  grpc::Status status = stub_->GetModelInfo(&context, request, &response);
  if (!status.ok()) return FromGrpc(status);
  return response;
}

bool DogClient::WaitForConnected(std::chrono::milliseconds timeout) const {
  return channel_->WaitForConnected(std::chrono::system_clock::now() + timeout);
}

absl::StatusOr<std::unique_ptr<StreamSession>> DogClient::OpenStream() const {
  return OpenStream(std::nullopt);
}

absl::StatusOr<std::unique_ptr<StreamSession>> DogClient::OpenStream(
    std::optional<std::chrono::system_clock::time_point> deadline) const {
  auto session = std::make_unique<StreamSession>(StreamSession::Key());
  session->context_ = std::make_unique<grpc::ClientContext>();
  if (deadline.has_value()) session->context_->set_deadline(*deadline);
  if (!options_.token.empty()) {
    session->context_->AddMetadata("authorization", absl::StrCat("Bearer ", options_.token));
  }
  session->stream_ = stub_->Stream(session->context_.get());
  if (session->stream_ == nullptr) return absl::InternalError("cannot open the Stream call");
  return session;
}

StreamSession::~StreamSession() {
  if (stream_ != nullptr && !finished_) {
    context_->TryCancel();
    stream_->Finish();
  }
}

bool StreamSession::Write(const v1::StreamRequest& request) {
  return !finished_ && stream_->Write(request);
}

bool StreamSession::WritesDone() { return !finished_ && stream_->WritesDone(); }

std::optional<v1::StreamResponse> StreamSession::Read() {
  if (finished_) return std::nullopt;
  v1::StreamResponse response;
  if (!stream_->Read(&response)) return std::nullopt;
  return response;
}

void StreamSession::Cancel() { context_->TryCancel(); }

absl::Status StreamSession::Finish() {
  if (!finished_) {
    final_status_ = FromGrpc(stream_->Finish());
    finished_ = true;
  }
  return final_status_;
}

}  // namespace dog::client
