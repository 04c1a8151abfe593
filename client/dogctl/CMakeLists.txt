# dogctl: the command-line client. Subcommands live in dogctl_lib so tests can call them.

# Flag parsing, progress display and latency percentiles (no gRPC): also used by test tools.
add_library(dogctl_support flags.cc latency_stats.cc progress.cc)
target_include_directories(dogctl_support PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(dogctl_support PUBLIC absl::status PRIVATE absl::strings absl::str_format)

# The thesis' DOG picture (core grid + OpenCV, no protobuf).
add_library(dog_render dog_render.cc)
target_include_directories(dog_render PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(dog_render PUBLIC dog_core_grid opencv_core absl::status absl::statusor
                      PRIVATE opencv_imgproc opencv_imgcodecs absl::strings)

add_library(dogctl_lib
  client_flags.cc
  frame_source.cc
  render_command.cc
  replay_command.cc
  replay_report.cc
  replay_runner.cc
  result_sink.cc)
target_include_directories(dogctl_lib PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(dogctl_lib
  PUBLIC dog_client dogctl_support dog_render dog_core_io dog_proto
  PRIVATE dog_wire absl::strings absl::str_format Threads::Threads)

add_executable(dogctl main.cc)
target_link_libraries(dogctl PRIVATE dogctl_lib)
