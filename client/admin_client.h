// Client of dog.v1.DogAdmin (model lifecycle: load, unload, reload, list, reload config). Shares
// a DogClient's channel and options (TLS, token; use an admin token). Thread-safe like DogClient.
#ifndef DOG_CLIENT_ADMIN_CLIENT_H_
#define DOG_CLIENT_ADMIN_CLIENT_H_

#include <chrono>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "client/dog_client.h"
#include "dog/v1/admin.grpc.pb.h"

namespace dog::client {

class AdminClient {
 public:
  // Uses `client`'s channel, token and deadline; `deadline` overrides the latter (loads are slow).
  explicit AdminClient(const DogClient& client,
                       std::chrono::milliseconds deadline = std::chrono::milliseconds(120000));

  absl::StatusOr<v1::ModelStatus> LoadModel(const std::string& name,
                                            const std::string& version = "") const;
  absl::StatusOr<v1::UnloadModelResponse> UnloadModel(const std::string& name,
                                                      const std::string& version = "") const;
  absl::StatusOr<v1::ReloadModelResponse> ReloadModel(const std::string& name,
                                                      const std::string& version = "") const;
  absl::StatusOr<v1::ListLoadedResponse> ListLoaded() const;
  absl::StatusOr<v1::ListLoadedResponse> ReloadConfig() const;

 private:
  void Prepare(grpc::ClientContext* context) const;

  std::unique_ptr<v1::DogAdmin::Stub> stub_;
  std::string token_;
  std::chrono::milliseconds deadline_;
};

}  // namespace dog::client

#endif  // DOG_CLIENT_ADMIN_CLIENT_H_
