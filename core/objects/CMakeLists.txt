# Dynamic objects from per-cell labels: DBSCAN / connected components, hulls, headings.
add_library(dog_core_objects
  cluster_relabel.cc
  connected_components.cc
  dbscan.cc
  hull.cc
  objects.cc
  sparse_clusters.cc
)
target_include_directories(dog_core_objects PUBLIC ${CMAKE_SOURCE_DIR})
target_include_directories(dog_core_objects SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(dog_core_objects
  PUBLIC dog_core_grid absl::status absl::statusor
  PRIVATE opencv_core opencv_imgproc absl::strings absl::str_format absl::flat_hash_map)
