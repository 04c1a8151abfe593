// Fuzz target: dog::io::RecordParser over arbitrary bytes. Must never crash, hang or allocate
// without bound, and must keep the documented invariants (checked; a violation aborts, which
// the fuzzer reports as a crash):
//  * records come out in order with consecutive record indices and strictly increasing offsets,
//    each lying wholly inside the input;
//  * frame_index counts the kGrid records before each record;
//  * the only error is DATA_LOSS, and it is sticky (the next call returns the same status).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "core/io/record_log.h"

namespace {

void Require(bool condition, const char* what) {
  if (!condition) {
    std::fprintf(stderr, "dogrec_fuzzer: invariant violated: %s\n", what);
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  dog::io::RecordParser parser(bytes);
  uint64_t expected_index = 0;
  uint64_t grids = 0;
  uint64_t end_of_previous = dog::io::kRecordingMagic.size();
  // Every record takes at least 9 bytes, so this bound is never reached by a correct parser.
  for (std::size_t step = 0; step <= size / 9 + 1; ++step) {
    absl::StatusOr<std::optional<dog::io::Record>> next = parser.Next();
    if (!next.ok()) {
      Require(next.status().code() == absl::StatusCode::kDataLoss, "error is DATA_LOSS");
      Require(parser.Next().status() == next.status(), "error is sticky");
      return 0;
    }
    if (!next->has_value()) {
      Require(end_of_previous == size, "clean end only after the last byte");
      Require(parser.Next().ok(), "end is stable");
      return 0;
    }
    const dog::io::Record& r = **next;
    Require(r.record_index == expected_index, "consecutive record indices");
    Require(r.frame_index == grids, "frame index counts preceding grids");
    Require(r.byte_offset == end_of_previous, "records are contiguous");
    Require(r.payload.size() <= dog::io::kMaxRecordBytes, "payload within limit");
    Require(r.byte_offset + 9 + r.payload.size() <= size, "record inside the input");
    Require(bytes.substr(r.byte_offset + 9, r.payload.size()) == r.payload, "payload bytes");
    end_of_previous = r.byte_offset + 9 + r.payload.size();
    ++expected_index;
    if (r.type == dog::io::RecordType::kGrid) ++grids;
  }
  Require(false, "parser terminates");
  return 0;
}
