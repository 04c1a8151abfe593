# Reliability (issue 9, docs/reliability.md): bad input at the edges, damaged model files,
# streams that end badly, tokens on every RPC, secrets kept out of logs — in-process servers on
# port 0 — and end-to-end faults with the real binaries (servers and clients killed mid-stream,
# damaged model repositories and recordings, atomic outputs under kill and a full disk).
# The overload and soak runs are scripts (scripts/overload.py, scripts/soak.py), not CTest cases.
if(NOT TARGET dog_server_test_support)
  return()
endif()

add_library(dog_reliability_test_util STATIC reliability_util.cc)
target_link_libraries(dog_reliability_test_util PUBLIC dog_server GTest::gtest)
target_include_directories(dog_reliability_test_util PUBLIC ${CMAKE_SOURCE_DIR})

dog_test(reliability_test
  SOURCES edge_input_test.cc stream_fault_test.cc auth_matrix_test.cc model_damage_test.cc
          admission_test.cc unload_race_test.cc
  LIBS dog_reliability_test_util dog_server_test_support dog_core_engine dog_test_util onnx_proto
  LABELS grpc reliability)
# Its own binary: it replaces the global operator new to record the largest allocation.
dog_test(reliability_alloc_test SOURCES declared_size_alloc_test.cc
  LIBS dog_server_test_support dog_test_util dog_test_largest_allocation LABELS grpc reliability)

include(${CMAKE_SOURCE_DIR}/tests/e2e/DogPython.cmake)
if(TARGET dogserve AND TARGET dogctl AND TARGET dog_make_recording)
  add_test(NAME e2e.reliability_faults
           COMMAND ${DOG_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/faults_e2e.py
                   --dogserve $<TARGET_FILE:dogserve> --dogctl $<TARGET_FILE:dogctl>
                   --make-recording $<TARGET_FILE:dog_make_recording>
                   --fixtures ${CMAKE_SOURCE_DIR}/tests/fixtures/models)
  foreach(binary dogserve dogctl dog_make_recording)
    dog_test_area_target(reliability ${binary})
  endforeach()
  set_tests_properties(e2e.reliability_faults PROPERTIES
    LABELS "e2e;reliability" TIMEOUT 300 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endif()
