// Frame-by-frame reading of a .dogrec recording: each kGrid record together with the records
// that follow it up to the next kGrid (ground truth, results).
#ifndef DOG_CLIENT_DOGCTL_FRAME_SOURCE_H_
#define DOG_CLIENT_DOGCTL_FRAME_SOURCE_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/io/record_log.h"
#include "dog/v1/grid.pb.h"
#include "dog/v1/ground_truth.pb.h"
#include "dog/v1/inference.pb.h"
#include "dog/v1/recording.pb.h"

namespace dog::dogctl {

// One frame as stored: the serialized DogGrid and the records attached to it.
struct RawFrame {
  uint64_t frame_index = 0;  // position among the kGrid records, from 0
  std::string grid_payload;
  std::vector<io::Record> attached;  // kGroundTruth / kResult records after the grid
};

class FrameSource {
 public:
  // NOT_FOUND / DATA_LOSS from the reader. Reads the header record when the file starts with
  // one (header() is then set).
  static absl::StatusOr<FrameSource> Open(const std::string& path);

  // The next frame, nullopt at the end, DATA_LOSS (from the reader, naming the record) for a
  // corrupt file or a second header record. A frame whose grid is intact is returned even when
  // a record after it is damaged (its attachments are those read before the damage); the next
  // call returns the DATA_LOSS.
  absl::StatusOr<std::optional<RawFrame>> Next();

  const std::optional<v1::RecordingHeader>& header() const { return header_; }

 private:
  explicit FrameSource(io::RecordReader reader) : reader_(std::move(reader)) {}

  io::RecordReader reader_;
  std::optional<io::Record> lookahead_;
  std::optional<v1::RecordingHeader> header_;
  uint64_t next_frame_ = 0;
  bool at_end_ = false;
};

// Number of frames (kGrid records) in the recording.
absl::StatusOr<uint64_t> CountFrames(const std::string& path);

// Frames and the span of their timestamps (for ETA and stream deadlines).
struct RecordingScan {
  uint64_t frames = 0;
  int64_t first_timestamp_us = 0;
  int64_t last_timestamp_us = 0;
};
// Reads every grid; DATA_LOSS for corrupt records or grids that do not parse.
absl::StatusOr<RecordingScan> ScanRecording(const std::string& path);

// A frame with its attachments parsed.
struct ParsedFrame {
  uint64_t frame_index = 0;
  v1::DogGrid grid;
  std::optional<v1::GroundTruth> truth;
  std::optional<v1::InferenceResponse> result;
};

// Parses a raw frame; DATA_LOSS naming the frame and record type when a payload does not parse.
absl::StatusOr<ParsedFrame> ParseFrame(const RawFrame& raw);

// Frame `frame_index` of the recording; OUT_OF_RANGE when it has fewer frames.
absl::StatusOr<ParsedFrame> ReadFrame(const std::string& path, uint64_t frame_index);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_FRAME_SOURCE_H_
