// gRPC server credentials from the config's PEM files (docs/serving.md, "Security").
#ifndef DOG_SERVER_TLS_CREDENTIALS_H_
#define DOG_SERVER_TLS_CREDENTIALS_H_

#include <memory>

#include "absl/status/statusor.h"
#include "grpcpp/security/server_credentials.h"
#include "server/config.h"

namespace dog::server {

// Insecure (no tls-cert), TLS (tls-cert + tls-key) or mTLS (plus tls-client-ca: every client must
// present a certificate signed by one of its CAs, verified during the handshake).
// INVALID_ARGUMENT naming the key when a file cannot be read or holds no PEM block. The files are
// read once (a restart picks up renewed certificates).
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> ServerCredentialsFor(
    const ServerConfig& config);

}  // namespace dog::server

#endif  // DOG_SERVER_TLS_CREDENTIALS_H_
