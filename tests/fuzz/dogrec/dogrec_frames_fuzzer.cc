// Fuzz target: bytes as a .dogrec file, read the way dogctl reads recordings (replay, eval,
// dataset, render): FrameSource over the file reader, ParseFrame, then every payload decoded by
// the wire codecs (DogGrid -> core Grid, ground truth -> planes against that grid's shape, stored
// results -> labels). Complements dogrec_fuzzer (framing invariants of the in-memory parser):
// to get past the framing to the payloads, the checksum of every complete record is repaired
// before the bytes are written (a mutated payload would otherwise almost never pass the CRC).
// Must never crash; every rejection is a status with a message.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include "client/dogctl/frame_source.h"
#include "client/dogctl/truth_planes.h"
#include "core/io/record_framing.h"
#include "core/io/record_log.h"
#include "google/protobuf/stubs/logging.h"
#include "wire/grid_codec.h"
#include "wire/response_codec.h"

namespace {

void Require(bool condition, const char* what) {
  if (!condition) {
    std::fprintf(stderr, "dogrec_frames_fuzzer: invariant violated: %s\n", what);
    std::abort();
  }
}

const std::string& ScratchPath() {
  static const std::string path = [] {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir != nullptr && *dir != '\0' ? dir : "/tmp") + "/dogrec_frames_fuzzer." +
           std::to_string(getpid()) + ".dogrec";
  }();
  return path;
}

// The input with the CRC field of every complete record after the magic set to the checksum of
// its type byte and payload (lengths, types and payloads stay as the fuzzer made them).
std::string WithRepairedChecksums(const uint8_t* data, size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  const std::size_t header = dog::io::internal::kRecordHeaderBytes;
  std::size_t pos = dog::io::kRecordingMagic.size();
  while (pos + header <= bytes.size()) {
    uint32_t length = 0;
    for (int i = 3; i >= 0; --i) length = length << 8 | static_cast<uint8_t>(bytes[pos + i]);
    if (length > bytes.size() - pos - header) break;
    const auto type = static_cast<uint8_t>(bytes[pos + 8]);
    const uint32_t crc = dog::io::internal::RecordChecksum(
        type, std::string_view(bytes).substr(pos + header, length));
    for (int i = 0; i < 4; ++i) bytes[pos + 4 + i] = static_cast<char>(crc >> (8 * i) & 0xff);
    pos += header + length;
  }
  return bytes;
}

void DecodeFrame(const dog::dogctl::RawFrame& raw) {
  const auto parsed = dog::dogctl::ParseFrame(raw);
  if (!parsed.ok()) {
    Require(parsed.status().code() == absl::StatusCode::kDataLoss, "ParseFrame: DATA_LOSS");
    return;
  }
  const auto grid = dog::wire::GridFromProto(parsed->grid);
  if (!grid.ok()) {
    Require(grid.status().code() == absl::StatusCode::kInvalidArgument &&
                !grid.status().message().empty(),
            "GridFromProto: INVALID_ARGUMENT with a message");
    return;
  }
  const int rows = grid->geometry().rows;
  const int cols = grid->geometry().cols;
  if (parsed->truth.has_value()) {
    const auto truth = dog::dogctl::TruthFromProto(*parsed->truth, rows, cols);
    if (truth.ok()) {
      const std::size_t cells = static_cast<std::size_t>(rows) * cols;
      Require(truth->labels.size() == cells && truth->heading.size() == cells, "truth planes");
    } else {
      Require(!truth.status().message().empty(), "TruthFromProto: message");
    }
  }
  if (parsed->result.has_value()) {
    const auto labels = dog::wire::LabelsFromResponse(*parsed->result);
    if (labels.ok()) {
      for (const uint8_t label : *labels) Require(label <= 2, "labels are 0, 1 or 2");
    } else {
      Require(!labels.status().message().empty(), "LabelsFromResponse: message");
    }
    for (const auto& object : parsed->result->objects()) (void)dog::wire::ObjectFromProto(object);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // Parse failures are expected here; protobuf's log line for each one only slows the run.
  static const bool quiet = (google::protobuf::SetLogHandler(nullptr), true);
  (void)quiet;
  const std::string& path = ScratchPath();
  const std::string bytes = WithRepairedChecksums(data, size);
  std::FILE* file = std::fopen(path.c_str(), "wb");
  Require(file != nullptr, "scratch file opens");
  Require(std::fwrite(bytes.data(), 1, size, file) == size && std::fclose(file) == 0,
          "scratch written");

  auto source = dog::dogctl::FrameSource::Open(path);
  if (source.ok()) {
    // Every record takes at least 9 bytes, so a correct reader ends within size / 9 + 1 frames.
    for (std::size_t step = 0;; ++step) {
      Require(step <= size / 9 + 1, "reader terminates");
      auto raw = source->Next();
      if (!raw.ok()) {
        Require(raw.status().code() == absl::StatusCode::kDataLoss, "Next: DATA_LOSS");
        break;
      }
      if (!raw->has_value()) break;
      DecodeFrame(**raw);
    }
  } else {
    Require(source.status().code() == absl::StatusCode::kDataLoss, "Open: DATA_LOSS");
  }
  (void)dog::dogctl::CountFrames(path);
  (void)dog::dogctl::ScanRecording(path);
  std::remove(path.c_str());
  return 0;
}
