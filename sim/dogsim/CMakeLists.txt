# The dogsim recording writer, dataset builder, renderer/report and CLI (protobuf lives here,
# not in dog_sim).
add_library(dog_sim_tools
  dataset.cc
  recording.cc
  render.cc
  report.cc)
target_include_directories(dog_sim_tools PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(dog_sim_tools
  PUBLIC dog_sim dog_wire dog_core_io dog_proto dog_core_grid absl::status absl::statusor
  PRIVATE dog_core_baseline opencv_core opencv_imgproc ZLIB::ZLIB absl::strings absl::str_format)

add_executable(dogsim main.cc)
target_link_libraries(dogsim PRIVATE dog_sim_tools dog_sim absl::strings absl::str_format)
