# dog_wire: the only place where protobuf meets core (grid, request parameters, responses).
add_library(dog_wire
  grid_codec.cc
  params_codec.cc
  response_codec.cc)
target_include_directories(dog_wire PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(dog_wire
  PUBLIC dog_proto dog_core_grid dog_core_baseline dog_core_objects absl::status absl::statusor
  PRIVATE absl::strings)
