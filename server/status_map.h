// The one mapping from core (absl) status codes to gRPC status codes (DESIGN §6, §7). Messages
// pass through unchanged; they name the offending field. docs/error-policy.md documents the table.
#ifndef DOG_SERVER_STATUS_MAP_H_
#define DOG_SERVER_STATUS_MAP_H_

#include "absl/status/status.h"
#include "dog/v1/inference.pb.h"
#include "grpcpp/support/status.h"

namespace dog::server {

grpc::StatusCode ToGrpcCode(absl::StatusCode code);
grpc::Status ToGrpcStatus(const absl::Status& status);
// The same mapping for in-band stream errors (FrameStatus.code uses gRPC numbering).
void ToFrameStatus(const absl::Status& status, v1::FrameStatus* out);

}  // namespace dog::server

#endif  // DOG_SERVER_STATUS_MAP_H_
