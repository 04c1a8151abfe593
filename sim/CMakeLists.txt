# dog_sim: the DOG simulator — scenes, agents, lidar, inverse sensor model, particle-filter DOG
# (Nuss et al.) and ground truth. No protobuf here; the recording writer and the `dogsim` CLI live
# in sim/dogsim/.
add_library(dog_sim
  common/normal_table.cc
  common/rng.cc
  common/thread_pool.cc
  filter/particle_filter.cc
  filter/particle_ops.cc
  scene/agents.cc
  scene/geometry.cc
  scene/scenario_arterial.cc
  scene/scenario_builder.cc
  scene/scenario_downtown.cc
  scene/scenario_intersection.cc
  scene/scenario_parking.cc
  scene/scenarios.cc
  scene/world.cc
  sensor/inverse_sensor_model.cc
  sensor/lidar.cc
  simulator.cc
  truth/ground_truth.cc)
target_include_directories(dog_sim PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(dog_sim
  PUBLIC dog_core_grid Eigen3::Eigen absl::status absl::statusor Threads::Threads
         opencv_core opencv_imgproc
  PRIVATE absl::strings absl::str_format)

# The recording writer and CLI need the wire codec and the record log.
if(TARGET dog_wire AND TARGET dog_core_io AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/dogsim/CMakeLists.txt)
  add_subdirectory(dogsim)
endif()

if(DOG_BUILD_BENCHMARKS)
  add_subdirectory(${CMAKE_SOURCE_DIR}/bench/sim ${CMAKE_BINARY_DIR}/bench/sim)
endif()
