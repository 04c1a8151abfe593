#include "client/dogctl/client_flags.h"

#include <chrono>
#include <cstdlib>

namespace dog::dogctl {

void AddClientFlags(FlagParser& parser, ClientFlags* flags) {
  parser.AddString("server", "ADDR",
                   "gRPC target: host:port, ipv4:a:p,b:q, dns:///name:port or unix:PATH",
                   &flags->server);
  parser.AddInt("deadline-ms", "N", "Deadline of each unary call in milliseconds",
                &flags->deadline_ms, 1, 3600 * 1000);
  parser.AddString("token", "TOKEN",
                   "Bearer token sent as 'authorization: Bearer TOKEN' (default: $DOGCTL_TOKEN)",
                   &flags->token);
  parser.AddString("tls-ca", "PEM", "Root certificates; enables TLS", &flags->tls_ca);
  parser.AddString("tls-cert", "PEM", "Client certificate chain for mTLS (with --tls-key)",
                   &flags->tls_cert);
  parser.AddString("tls-key", "PEM", "Client private key for mTLS (with --tls-cert)",
                   &flags->tls_key);
  parser.AddString("lb-policy", "POLICY",
                   "gRPC load-balancing policy across resolved addresses (round_robin, "
                   "pick_first)",
                   &flags->lb_policy);
}

client::ClientOptions ToClientOptions(const ClientFlags& flags) {
  client::ClientOptions options;
  options.deadline = std::chrono::milliseconds(flags.deadline_ms);
  options.token = flags.token;
  if (options.token.empty()) {
    if (const char* env = std::getenv("DOGCTL_TOKEN"); env != nullptr) options.token = env;
  }
  options.root_certs_path = flags.tls_ca;
  options.client_cert_path = flags.tls_cert;
  options.client_key_path = flags.tls_key;
  options.lb_policy = flags.lb_policy;
  return options;
}

}  // namespace dog::dogctl
