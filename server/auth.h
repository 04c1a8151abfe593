// Bearer-token authorisation of the gRPC services (docs/serving.md, "Security"). Tokens arrive as
// "authorization: Bearer <token>" metadata (what client/dog_client.h sends) and are compared in
// constant time with the tokens of two files, one token per line ('#' starts a comment):
//
//   - inference tokens (`inference-token-file`) authorise dog.v1.DogInference;
//   - admin tokens (`admin-token-file`) authorise dog.v1.DogAdmin, and DogInference too.
//
// A service whose token file is not configured is open — except DogAdmin when inference tokens
// are configured: a server that requires tokens for inference never leaves administration open
// (PERMISSION_DENIED until an admin token file is configured). grpc.health.v1 is never checked
// (Kubernetes' native probes send no metadata); reflection is governed by the `reflection` key.
//
// Missing or unknown tokens: UNAUTHENTICATED; an inference token on DogAdmin: PERMISSION_DENIED.
// Thread-safe: Check() runs concurrently with Update() (token rotation on SIGHUP).
#ifndef DOG_SERVER_AUTH_H_
#define DOG_SERVER_AUTH_H_

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "grpcpp/server_context.h"
#include "server/config.h"

namespace dog::server {

enum class AuthScope { kInference, kAdmin };

class Authorizer {
 public:
  Authorizer() = default;

  // Reads the token files of `config`; on error (unreadable file, a file without any token)
  // keeps the previous tokens. INVALID_ARGUMENT / NOT_FOUND naming the key and the file.
  absl::Status Update(const ServerConfig& config);

  // OK, UNAUTHENTICATED or PERMISSION_DENIED (see the header comment). `metadata_value` is the
  // call's "authorization" value ("" when absent).
  absl::Status Check(absl::string_view metadata_value, AuthScope scope) const;
  absl::Status Check(const grpc::CallbackServerContext& context, AuthScope scope) const;

  bool inference_protected() const;

 private:
  struct Tokens {
    std::vector<std::string> inference;
    std::vector<std::string> admin;
  };
  std::shared_ptr<const Tokens> Snapshot() const;

  mutable std::mutex mu_;
  std::shared_ptr<const Tokens> tokens_ = std::make_shared<const Tokens>();
};

// The tokens of a token file (one per line, blank lines and '#' comments skipped, surrounding
// whitespace trimmed). NOT_FOUND when unreadable, INVALID_ARGUMENT when it holds no token.
absl::StatusOr<std::vector<std::string>> ReadTokenFile(const std::string& key,
                                                       const std::string& path);

// Constant-time (in the token's length) comparison.
bool TokenEquals(absl::string_view a, absl::string_view b);

}  // namespace dog::server

#endif  // DOG_SERVER_AUTH_H_
