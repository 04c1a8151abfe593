# dog_make_recording: programmatic .dogrec recordings for end-to-end and Python tests.
add_executable(dog_make_recording make_recording.cc)
target_link_libraries(dog_make_recording
  PRIVATE dog_test_util dog_wire dog_core_io dog_proto dogctl_support absl::strings)
target_include_directories(dog_make_recording PRIVATE ${CMAKE_SOURCE_DIR})
