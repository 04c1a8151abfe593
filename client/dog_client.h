// C++ client library for dog.v1.DogInference: synchronous calls with deadlines, and a
// bidirectional streaming session. Thread-safe: one DogClient may be shared by many threads
// (gRPC channels are); a StreamSession belongs to one writer thread and one reader thread.
#ifndef DOG_CLIENT_DOG_CLIENT_H_
#define DOG_CLIENT_DOG_CLIENT_H_

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "dog/v1/inference.grpc.pb.h"

namespace dog::client {

struct ClientOptions {
  // Per-call deadline for unary calls.
  std::chrono::milliseconds deadline{5000};
  // Largest message accepted from the server (responses carry planes).
  int max_receive_bytes = 64 << 20;
  int max_send_bytes = 64 << 20;
  // Bearer token sent as "authorization: Bearer <token>" when non-empty.
  std::string token;
  // TLS: PEM file paths; empty root_certs_path means plaintext.
  std::string root_certs_path;
  std::string client_cert_path;
  std::string client_key_path;
  // gRPC load-balancing policy when the target resolves to several addresses; "" = gRPC's
  // default (pick_first). With a policy set the channel also watches each server's health
  // (grpc.health.v1, service ""): a server that went NOT_SERVING (shutting down) gets no new
  // calls; when none is left, calls fail UNAVAILABLE "backend unhealthy" (retryable).
  std::string lb_policy = "round_robin";
  // A connection of this client's own: gRPC otherwise lets channels to the same target with the
  // same arguments share one connection (load generators open several to spread the transport).
  bool own_connection = false;
};

// Maps a grpc::Status to an absl::Status with the same code and message.
absl::Status FromGrpc(const grpc::Status& status);

class StreamSession;

class DogClient {
 public:
  // `target` is a gRPC target ("host:port", "ipv4:127.0.0.1:1,127.0.0.1:2", "dns:///name:port").
  static absl::StatusOr<DogClient> Connect(const std::string& target, ClientOptions options = {});

  absl::StatusOr<v1::InferenceResponse> Segment(const v1::InferenceRequest& request) const;
  absl::StatusOr<v1::InferenceResponse> Orient(const v1::InferenceRequest& request) const;
  absl::StatusOr<v1::InferenceResponse> Baseline(const v1::InferenceRequest& request) const;
  // Dispatches on task (TASK_SEGMENT, TASK_ORIENT, TASK_BASELINE).
  absl::StatusOr<v1::InferenceResponse> Run(v1::Task task,
                                            const v1::InferenceRequest& request) const;
  absl::StatusOr<v1::ListModelsResponse> ListModels() const;
  absl::StatusOr<v1::ModelInfo> GetModelInfo(const std::string& name,
                                             const std::string& version = "") const;
  // Registers the sealed memfd at `path` (/proc/<pid>/fd/<fd>) under `name` with the server
  // (shared memory: docs/shared-memory.md; SharedMemoryRegion does this for its own regions).
  absl::Status RegisterSharedMemory(const std::string& name, const std::string& path,
                                    uint64_t byte_size) const;
  absl::Status UnregisterSharedMemory(const std::string& name) const;
  // Blocks until the channel is connected or `timeout` passes.
  bool WaitForConnected(std::chrono::milliseconds timeout) const;

  // Opens a Stream call (no deadline; cancel with StreamSession::Cancel).
  absl::StatusOr<std::unique_ptr<StreamSession>> OpenStream() const;
  // Opens a Stream call that the server and client end with DEADLINE_EXCEEDED at `deadline`
  // (none when nullopt). Carries the bearer token like the unary calls.
  absl::StatusOr<std::unique_ptr<StreamSession>> OpenStream(
      std::optional<std::chrono::system_clock::time_point> deadline) const;

  const ClientOptions& options() const { return options_; }
  v1::DogInference::Stub& stub() const { return *stub_; }
  // The channel (shared with other stubs, e.g. AdminClient in client/admin_client.h).
  const std::shared_ptr<grpc::Channel>& channel() const { return channel_; }
  // The per-call set-up every call of this client gets (deadline, bearer token), for callers
  // that drive calls on channel() themselves (dogctl bench's asynchronous generic calls).
  void PrepareContext(grpc::ClientContext* context) const { Prepare(context); }

 private:
  DogClient(std::shared_ptr<grpc::Channel> channel, ClientOptions options);
  void Prepare(grpc::ClientContext* context) const;

  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::DogInference::Stub> stub_;
  ClientOptions options_;
};

// One open Stream call. Write() and Read() may be called from two different threads. Cancel()
// may be called from any thread at any time. Finish() is called after Read() returned nullopt and
// the writing thread stopped writing; later calls return the same status.
class StreamSession {
 public:
  // Only DogClient can make the key, so only DogClient::OpenStream creates sessions.
  class Key {
    friend class DogClient;
    Key() = default;
  };
  explicit StreamSession(Key) {}
  StreamSession(const StreamSession&) = delete;
  StreamSession& operator=(const StreamSession&) = delete;
  ~StreamSession();  // cancels the call if it is still open
  // False when the stream is closed (read Finish() for why).
  bool Write(const v1::StreamRequest& request);
  // Half-closes the sending side.
  bool WritesDone();
  // The next response, or nullopt when the server closed the stream.
  std::optional<v1::StreamResponse> Read();
  void Cancel();
  // Final status of the call (after Read() returned nullopt).
  absl::Status Finish();

 private:
  friend class DogClient;
  std::unique_ptr<grpc::ClientContext> context_;
  std::unique_ptr<grpc::ClientReaderWriter<v1::StreamRequest, v1::StreamResponse>> stream_;
  bool finished_ = false;
  absl::Status final_status_;
};

}  // namespace dog::client

#endif  // DOG_CLIENT_DOG_CLIENT_H_
