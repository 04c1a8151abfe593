# dog_core_eval: evaluation on DOG-occupied cells (thesis §5.1, §5.2): ROC, AUC, confusion
# metrics of the dynamic class, heading errors, per-group accumulation. No gRPC or protobuf.
add_library(dog_core_eval
  classification.cc
  evaluation.cc
  heading.cc
  roc.cc)
target_include_directories(dog_core_eval PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(dog_core_eval
  PUBLIC dog_core_grid absl::status absl::statusor
  PRIVATE dog_core_objects absl::strings)
