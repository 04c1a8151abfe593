// Connection flags shared by the dogctl subcommands that talk to a server.
#ifndef DOG_CLIENT_DOGCTL_CLIENT_FLAGS_H_
#define DOG_CLIENT_DOGCTL_CLIENT_FLAGS_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "client/dog_client.h"
#include "client/dogctl/flags.h"

namespace dog::dogctl {

struct ClientFlags {
  std::string server = "localhost:50051";
  int64_t deadline_ms = 5000;
  std::string token;  // or the DOGCTL_TOKEN environment variable
  std::string tls_ca;
  std::string tls_cert;
  std::string tls_key;
  std::string lb_policy = "round_robin";
};

// Registers --server, --deadline-ms, --token, --tls-ca, --tls-cert, --tls-key, --lb-policy.
void AddClientFlags(FlagParser& parser, ClientFlags* flags);

// Options for DogClient::Connect; the token falls back to $DOGCTL_TOKEN when --token is unset.
client::ClientOptions ToClientOptions(const ClientFlags& flags);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_CLIENT_FLAGS_H_
