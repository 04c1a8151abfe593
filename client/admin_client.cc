#include "client/admin_client.h"

#include "absl/strings/str_cat.h"
#include "grpcpp/channel.h"

namespace dog::client {

AdminClient::AdminClient(const DogClient& client, std::chrono::milliseconds deadline)
    : stub_(v1::DogAdmin::NewStub(std::shared_ptr<grpc::ChannelInterface>(client.channel()))),
      token_(client.options().token),
      deadline_(deadline) {}

void AdminClient::Prepare(grpc::ClientContext* context) const {
  context->set_deadline(std::chrono::system_clock::now() + deadline_);
  if (!token_.empty()) context->AddMetadata("authorization", absl::StrCat("Bearer ", token_));
}

absl::StatusOr<v1::ModelStatus> AdminClient::LoadModel(const std::string& name,
                                                       const std::string& version) const {
  grpc::ClientContext context;
  Prepare(&context);
  v1::LoadModelRequest request;
  request.set_name(name);
  request.set_version(version);
  v1::ModelStatus response;
  if (grpc::Status s = stub_->LoadModel(&context, request, &response); !s.ok()) {
    return FromGrpc(s);
  }
  return response;
}

absl::StatusOr<v1::UnloadModelResponse> AdminClient::UnloadModel(const std::string& name,
                                                                 const std::string& version) const {
  grpc::ClientContext context;
  Prepare(&context);
  v1::UnloadModelRequest request;
  request.set_name(name);
  request.set_version(version);
  v1::UnloadModelResponse response;
  if (grpc::Status s = stub_->UnloadModel(&context, request, &response); !s.ok()) {
    return FromGrpc(s);
  }
  return response;
}

absl::StatusOr<v1::ReloadModelResponse> AdminClient::ReloadModel(const std::string& name,
                                                                 const std::string& version) const {
  grpc::ClientContext context;
  Prepare(&context);
  v1::ReloadModelRequest request;
  request.set_name(name);
  request.set_version(version);
  v1::ReloadModelResponse response;
  if (grpc::Status s = stub_->ReloadModel(&context, request, &response); !s.ok()) {
    return FromGrpc(s);
  }
  return response;
}

absl::StatusOr<v1::ListLoadedResponse> AdminClient::ListLoaded() const {
  grpc::ClientContext context;
  Prepare(&context);
  v1::ListLoadedResponse response;
  if (grpc::Status s = stub_->ListLoaded(&context, v1::ListLoadedRequest(), &response); !s.ok()) {
    return FromGrpc(s);
  }
  return response;
}

absl::StatusOr<v1::ListLoadedResponse> AdminClient::ReloadConfig() const {
  grpc::ClientContext context;
  Prepare(&context);
  v1::ListLoadedResponse response;
  if (grpc::Status s = stub_->ReloadConfig(&context, v1::ReloadConfigRequest(), &response);
      !s.ok()) {
    return FromGrpc(s);
  }
  return response;
}

}  // namespace dog::client
