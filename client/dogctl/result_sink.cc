#include "client/dogctl/result_sink.h"

#include <utility>

namespace dog::dogctl {

absl::StatusOr<ResultSink> ResultSink::Create(const std::string& path,
                                              const v1::RecordingHeader& header) {
  if (path.empty()) return ResultSink(std::nullopt);
  auto writer = io::RecordWriter::Create(path);
  if (!writer.ok()) return writer.status();
  if (absl::Status s = writer->Append(io::RecordType::kHeader, header.SerializeAsString());
      !s.ok()) {
    return s;
  }
  return ResultSink(*std::move(writer));
}

absl::Status ResultSink::Write(const RawFrame& frame, const v1::InferenceResponse* result) {
  if (!writer_.has_value()) return absl::OkStatus();
  if (absl::Status s = writer_->Append(io::RecordType::kGrid, frame.grid_payload); !s.ok()) {
    return s;
  }
  if (result != nullptr) {
    if (absl::Status s = writer_->Append(io::RecordType::kResult, result->SerializeAsString());
        !s.ok()) {
      return s;
    }
  }
  for (const io::Record& record : frame.attached) {
    if (record.type != io::RecordType::kGroundTruth) continue;  // old results are replaced
    if (absl::Status s = writer_->Append(record.type, record.payload); !s.ok()) return s;
  }
  return absl::OkStatus();
}

absl::Status ResultSink::Close() {
  if (!writer_.has_value()) return absl::OkStatus();
  absl::Status status = writer_->Close();
  writer_.reset();
  return status;
}

}  // namespace dog::dogctl
