# Recording files (.dogrec framed log), NPY export, PNG encoding and shared-memory files. No protobuf here:
# payloads are opaque bytes.
add_library(dog_core_io
  atomic_file.cc
  npy_writer.cc
  png_writer.cc
  record_framing.cc
  record_log.cc
  shared_memory.cc
)
target_include_directories(dog_core_io PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(dog_core_io
  PUBLIC absl::status absl::statusor absl::strings
  PRIVATE ZLIB::ZLIB absl::str_format)
