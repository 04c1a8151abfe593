# Server tests: unit tests of the server's parts, in-process servers on port 0 called through the
# real client, and tests of the built dogserve binary.
add_library(dog_server_test_support STATIC server_fixture.cc grpc_probe.cc model_repo.cc)
target_link_libraries(dog_server_test_support
  PUBLIC dog_server dog_client dog_wire dog_test_util GTest::gtest gRPC::grpc++)
target_include_directories(dog_server_test_support PUBLIC ${CMAKE_SOURCE_DIR})

dog_test(server_unit_test SOURCES unit_test.cc config_test.cc model_config_test.cc LIBS dog_server)
# KeepFreedFrameMemory changes the process's allocator: a binary of its own.
dog_test(server_frame_memory_test SOURCES frame_memory_test.cc LIBS dog_server LABELS unit)
# When the dynamic batcher lets a batch leave: idle model, announced frames, busy model.
dog_test(server_batcher_test SOURCES batcher_test.cc LIBS dog_server dog_test_util)
# Placement on several devices and the batcher's balancing across them (no gRPC, no GPU).
dog_test(server_device_test SOURCES device_placement_test.cc
  LIBS dog_server_test_support dog_core_engine)
dog_test(server_rpc_test
  SOURCES baseline_rpc_test.cc service_rpc_test.cc stream_rpc_test.cc bad_input_test.cc
          scheduling_test.cc
  LIBS dog_server_test_support dog_core_baseline dog_core_objects LABELS grpc)
dog_test(dogserve_binary_test SOURCES dogserve_binary_test.cc LIBS dog_server_test_support LABELS grpc)
target_compile_definitions(dogserve_binary_test PRIVATE DOGSERVE_PATH="$<TARGET_FILE:dogserve>")
add_dependencies(dogserve_binary_test dogserve)

# CNN models (engine fixtures on the cpu backend): Segment/Orient, batching and scheduling,
# lifecycle (admin RPCs, config reload), security (TLS, mTLS, tokens).
dog_test(server_cnn_test
  SOURCES cnn_rpc_test.cc batching_test.cc lifecycle_test.cc stream_cnn_test.cc
  LIBS dog_server_test_support dog_core_objects dog_core_grid LABELS grpc)
dog_test(server_security_test SOURCES security_test.cc LIBS dog_server_test_support LABELS grpc)
# Shared memory: registration, planes and answers in a region, bad references (baseline and an
# orientation-head fixture model).
dog_test(server_shared_memory_test SOURCES shared_memory_rpc_test.cc
  LIBS dog_server_test_support dog_core_io LABELS grpc)

# The cuda backend behind the RPCs (label gpu: skips without a visible CUDA device).
if(TARGET dog_core_engine_cuda)
  dog_test(server_gpu_test SOURCES gpu_serving_test.cc
    LIBS dog_server_test_support dog_core_engine_cuda dog_core_grid LABELS grpc gpu)
endif()
