# The Nuss et al. per-cell Mahalanobis decision (thesis §4.1.2).
add_library(dog_core_baseline nuss_baseline.cc)
target_include_directories(dog_core_baseline PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(dog_core_baseline
  PUBLIC dog_core_grid absl::status
  PRIVATE absl::strings absl::str_format)
