# dog_server: the gRPC adapter over core — model registry and manager, CNN servables (core/engine)
# behind per-model dynamic batchers, worker pool, callback services (DogInference, DogAdmin),
# metrics, health, reflection, TLS and tokens, configuration. Nothing depends on it except the dogserve binary and tests.
add_library(dog_server
  admin_service.cc
  auth.cc
  baseline_comparison.cc
  baseline_servable.cc
  batcher.cc
  cnn_loader.cc
  cnn_servable.cc
  config.cc
  dog_server.cc
  inference_handler.cc
  inference_service.cc
  memory_trimmer.cc
  metrics.cc
  model_config.cc
  model_manager.cc
  model_registry.cc
  registry_setup.cc
  shared_memory_frame.cc
  shared_memory_registry.cc
  status_map.cc
  stream_reactor.cc
  tls_credentials.cc
  worker_pool.cc)
target_include_directories(dog_server PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(dog_server
  PUBLIC dog_wire dog_proto dog_core_io dog_core_grid dog_core_baseline dog_core_objects dog_core_engine
         gRPC::grpc++ prometheus-cpp::core prometheus-cpp::pull
         absl::status absl::statusor absl::any_invocable Threads::Threads
  PRIVATE gRPC::grpc++_reflection yaml-cpp absl::strings absl::str_format)

add_subdirectory(bin)

if(DOG_BUILD_BENCHMARKS AND TARGET dog_sim)
  add_subdirectory(${CMAKE_SOURCE_DIR}/bench/serving ${CMAKE_BINARY_DIR}/bench/serving)
endif()
