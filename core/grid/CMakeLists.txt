# dog_core_grid: the in-memory DOG frame, wire plane codecs, validation, derived quantities and
# the thesis' CNN input encodings. Depends on abseil only.
add_library(dog_core_grid
  derived.cc
  encoding.cc
  grid.cc
  plane_codec.cc
  validate.cc)
target_include_directories(dog_core_grid PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(dog_core_grid PUBLIC absl::status absl::statusor PRIVATE absl::strings)
