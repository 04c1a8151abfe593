// Test-side probes of the standard services through gRPC's generic (untyped) API, since the
// health and reflection protos are not installed as C++ headers: hand-encoded protobuf.
#ifndef DOG_TESTS_SERVER_GRPC_PROBE_H_
#define DOG_TESTS_SERVER_GRPC_PROBE_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "grpcpp/channel.h"

namespace dog::server::testing {

// grpc.health.v1.Health/Check for `service`: 1 SERVING, 2 NOT_SERVING, 3 SERVICE_UNKNOWN (the
// ServingStatus value); the call's error (e.g. NOT_FOUND for an unknown service) otherwise.
absl::StatusOr<int> HealthCheck(const std::shared_ptr<grpc::Channel>& channel,
                                const std::string& service);

// grpc.reflection.v1alpha list_services: the raw serialized ServerReflectionResponse (tests look
// for service names in it).
absl::StatusOr<std::string> ReflectionListServices(const std::shared_ptr<grpc::Channel>& channel);

// Plain HTTP/1.0 GET of http://127.0.0.1:port/path; the response body.
absl::StatusOr<std::string> HttpGet(int port, const std::string& path);

}  // namespace dog::server::testing

#endif  // DOG_TESTS_SERVER_GRPC_PROBE_H_
