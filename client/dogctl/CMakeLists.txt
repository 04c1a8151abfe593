# dogctl: the command-line client. Subcommands live in dogctl_lib so tests can call them.

# Flag parsing, progress display and latency percentiles (no gRPC): also used by test tools.
add_library(dogctl_support flags.cc latency_stats.cc progress.cc)
target_include_directories(dogctl_support PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(dogctl_support PUBLIC absl::status PRIVATE absl::strings absl::str_format)

# The thesis' DOG picture (core grid + OpenCV, no protobuf).
add_library(dog_render dog_render.cc)
target_include_directories(dog_render PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(dog_render PUBLIC dog_core_grid opencv_core absl::status absl::statusor
                      PRIVATE dog_core_io opencv_imgproc absl::strings)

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

# The bench, label, eval and dataset subcommands and their helpers.
add_library(dogctl_tools
  annotation_geometry.cc
  annotation_model.cc
  bench_command.cc
  bench_frames.cc
  bench_load.cc
  bench_output.cc
  bench_shared_memory.cc
  bench_stats.cc
  auto_filter.cc
  coco_format.cc
  cvat_format.cc
  dataset_command.cc
  dataset_manifest.cc
  dataset_shard.cc
  eval_command.cc
  eval_report.cc
  eval_runner.cc
  json_fields.cc
  label_command.cc
  label_import.cc
  label_import_command.cc
  label_runner.cc
  label_truth.cc
  labelstudio_format.cc
  line_plot.cc
  output_files.cc
  replay_bench.cc
  truth_planes.cc)
target_include_directories(dogctl_tools PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(dogctl_tools
  PUBLIC dogctl_lib dog_core_eval dog_core_grid dog_core_io dog_core_objects
         nlohmann_json::nlohmann_json
  PRIVATE dog_wire dog_render tinyxml2::tinyxml2 gRPC::grpc++ Threads::Threads opencv_core opencv_imgproc
          absl::strings absl::str_format)
target_link_libraries(dogctl PRIVATE dogctl_tools)
