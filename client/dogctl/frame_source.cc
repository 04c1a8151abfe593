#include "client/dogctl/frame_source.h"

#include <utility>

#include "absl/strings/str_cat.h"

namespace dog::dogctl {

absl::StatusOr<FrameSource> FrameSource::Open(const std::string& path) {
  auto reader = io::RecordReader::Open(path);
  if (!reader.ok()) return reader.status();
  FrameSource source(*std::move(reader));
  auto first = source.reader_.Next();
  if (!first.ok()) return first.status();
  if (first->has_value() && (*first)->type == io::RecordType::kHeader) {
    v1::RecordingHeader header;
    if (!header.ParseFromString((*first)->payload)) {
      return absl::DataLossError(absl::StrCat(path, ": record 0: header does not parse"));
    }
    source.header_ = std::move(header);
  } else {
    // The first record when it is not a header, or nothing: a file holding only the magic has
    // no frames. (Found by dogrec_frames_fuzzer: this dereferenced the empty optional.)
    source.lookahead_ = std::move(*first);
  }
  return source;
}

absl::StatusOr<std::optional<RawFrame>> FrameSource::Next() {
  // Skip anything before the next grid (attachments without a frame are ignored).
  while (true) {
    if (!lookahead_.has_value()) {
      if (at_end_) return std::nullopt;
      auto record = reader_.Next();
      if (!record.ok()) return record.status();
      if (!record->has_value()) {
        at_end_ = true;
        return std::nullopt;
      }
      lookahead_ = *std::move(*record);
    }
    if (lookahead_->type == io::RecordType::kGrid) break;
    if (lookahead_->type == io::RecordType::kHeader) {
      return absl::DataLossError(
          absl::StrCat("record ", lookahead_->record_index, ": unexpected second header"));
    }
    lookahead_.reset();
  }
  RawFrame frame;
  frame.frame_index = next_frame_++;
  frame.grid_payload = std::move(lookahead_->payload);
  lookahead_.reset();
  while (true) {
    auto record = reader_.Next();
    // Damage after this frame's grid: the frame read so far is intact and is returned; the
    // reader stays at its error, so the next call reports it. (Returning the error here made
    // the last intact frame before damage unreadable, e.g. for `dogctl render --frame`.)
    if (!record.ok()) break;
    if (!record->has_value()) {
      at_end_ = true;
      break;
    }
    if ((*record)->type == io::RecordType::kGrid || (*record)->type == io::RecordType::kHeader) {
      lookahead_ = *std::move(*record);
      break;
    }
    frame.attached.push_back(*std::move(*record));
  }
  return frame;
}

absl::StatusOr<uint64_t> CountFrames(const std::string& path) {
  auto reader = io::RecordReader::Open(path);
  if (!reader.ok()) return reader.status();
  uint64_t frames = 0;
  while (true) {
    auto record = reader->Next();
    if (!record.ok()) return record.status();
    if (!record->has_value()) return frames;
    if ((*record)->type == io::RecordType::kGrid) ++frames;
  }
}

absl::StatusOr<RecordingScan> ScanRecording(const std::string& path) {
  auto source = FrameSource::Open(path);
  if (!source.ok()) return source.status();
  RecordingScan scan;
  v1::DogGrid grid;
  while (true) {
    auto raw = source->Next();
    if (!raw.ok()) return raw.status();
    if (!raw->has_value()) return scan;
    if (!grid.ParseFromString((*raw)->grid_payload)) {
      return absl::DataLossError(absl::StrCat(path, ": frame ", (*raw)->frame_index,
                                              ": grid record does not parse as dog.v1.DogGrid"));
    }
    if (scan.frames == 0) scan.first_timestamp_us = grid.timestamp_us();
    scan.last_timestamp_us = grid.timestamp_us();
    ++scan.frames;
  }
}

absl::StatusOr<ParsedFrame> ParseFrame(const RawFrame& raw) {
  ParsedFrame frame;
  frame.frame_index = raw.frame_index;
  if (!frame.grid.ParseFromString(raw.grid_payload)) {
    return absl::DataLossError(
        absl::StrCat("frame ", raw.frame_index, ": grid record does not parse as dog.v1.DogGrid"));
  }
  for (const io::Record& record : raw.attached) {
    if (record.type == io::RecordType::kGroundTruth) {
      v1::GroundTruth truth;
      if (!truth.ParseFromString(record.payload)) {
        return absl::DataLossError(
            absl::StrCat("frame ", raw.frame_index, ": ground-truth record does not parse"));
      }
      frame.truth = std::move(truth);
    } else if (record.type == io::RecordType::kResult) {
      v1::InferenceResponse result;
      if (!result.ParseFromString(record.payload)) {
        return absl::DataLossError(
            absl::StrCat("frame ", raw.frame_index, ": result record does not parse"));
      }
      frame.result = std::move(result);
    }
  }
  return frame;
}

absl::StatusOr<ParsedFrame> ReadFrame(const std::string& path, uint64_t frame_index) {
  auto source = FrameSource::Open(path);
  if (!source.ok()) return source.status();
  uint64_t frames = 0;
  while (true) {
    auto raw = source->Next();
    if (!raw.ok()) return raw.status();
    if (!raw->has_value()) {
      return absl::OutOfRangeError(
          absl::StrCat("frame ", frame_index, " requested but ", path, " has ", frames, " frames"));
    }
    ++frames;
    if ((*raw)->frame_index == frame_index) return ParseFrame(**raw);
  }
}

}  // namespace dog::dogctl
