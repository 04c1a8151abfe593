// The --out recording of dogctl replay: a header, then per frame the input grid record, the
// kResult record (serialized dog.v1.InferenceResponse) when the frame succeeded, and the frame's
// ground-truth records copied from the input. Written through io::RecordWriter, so the file
// appears under its name only after Close() (atomic rename).
#ifndef DOG_CLIENT_DOGCTL_RESULT_SINK_H_
#define DOG_CLIENT_DOGCTL_RESULT_SINK_H_

#include <optional>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/dogctl/frame_source.h"
#include "core/io/record_log.h"
#include "dog/v1/inference.pb.h"
#include "dog/v1/recording.pb.h"

namespace dog::dogctl {

class ResultSink {
 public:
  // An empty `path` gives a sink that discards everything.
  static absl::StatusOr<ResultSink> Create(const std::string& path,
                                           const v1::RecordingHeader& header);

  // `result` is null for a failed frame (only the grid and ground truth are written).
  absl::Status Write(const RawFrame& frame, const v1::InferenceResponse* result);
  // Renames the file into place. Without Close() the partial file is removed.
  absl::Status Close();

 private:
  explicit ResultSink(std::optional<io::RecordWriter> writer) : writer_(std::move(writer)) {}
  std::optional<io::RecordWriter> writer_;
};

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_RESULT_SINK_H_
