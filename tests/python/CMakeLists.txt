# Python tests: stubs generated from proto/ (and the standard health proto kept here) with
# Debian's protoc + grpc_python_plugin into the build tree at build time, then a unittest against
# a dogserve it starts. Label: python.
include(${CMAKE_SOURCE_DIR}/tests/e2e/DogPython.cmake)
find_program(DOG_GRPC_PYTHON_PLUGIN grpc_python_plugin)
if(NOT DOG_GRPC_PYTHON_PLUGIN)
  message(WARNING "tests/python: grpc_python_plugin not found (Debian protobuf-compiler-grpc); "
                  "Python tests are not registered")
  return()
endif()
execute_process(COMMAND ${DOG_PYTHON3} -c "import grpc, google.protobuf"
                RESULT_VARIABLE _dog_py_grpc OUTPUT_QUIET ERROR_QUIET)
if(NOT _dog_py_grpc EQUAL 0)
  message(WARNING "tests/python: ${DOG_PYTHON3} cannot import grpc/google.protobuf (install "
                  "python3-grpcio python3-protobuf); the Python tests will fail")
endif()

set(_gen ${DOG_PY_GEN})
set(_health ${CMAKE_CURRENT_SOURCE_DIR}/proto/health_check.proto)
set(_outputs ${_gen}/health_check_pb2.py ${_gen}/health_check_pb2_grpc.py)
foreach(proto ${DOG_PROTO_FILES})
  get_filename_component(_name ${proto} NAME_WE)
  list(APPEND _outputs ${_gen}/dog/v1/${_name}_pb2.py ${_gen}/dog/v1/${_name}_pb2_grpc.py)
endforeach()
add_custom_command(
  OUTPUT ${_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_gen}
  COMMAND protobuf::protoc -I${CMAKE_SOURCE_DIR}/proto --python_out=${_gen}
          --grpc_python_out=${_gen} --plugin=protoc-gen-grpc_python=${DOG_GRPC_PYTHON_PLUGIN}
          ${DOG_PROTO_FILES}
  COMMAND protobuf::protoc -I${CMAKE_CURRENT_SOURCE_DIR}/proto --python_out=${_gen}
          --grpc_python_out=${_gen} --plugin=protoc-gen-grpc_python=${DOG_GRPC_PYTHON_PLUGIN}
          ${_health}
  DEPENDS ${DOG_PROTO_FILES} ${_health}
  COMMENT "Generating Python gRPC stubs for dog.v1 and grpc.health.v1"
  VERBATIM)
add_custom_target(dog_python_stubs ALL DEPENDS ${_outputs})
# Fixture: builds the stubs before any test that imports them (a build of selected targets may
# not have made them).
add_test(NAME python.stubs
         COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target dog_python_stubs)
set_tests_properties(python.stubs PROPERTIES
  LABELS python TIMEOUT 120 FIXTURES_SETUP dog_python_stubs)

if(NOT TARGET dogserve)
  message(WARNING "tests/python: no dogserve target; the Python tests are not registered")
  return()
endif()
add_test(NAME python.dogserve_client
         COMMAND ${DOG_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_dogserve.py)
set_tests_properties(python.dogserve_client PROPERTIES
  LABELS python TIMEOUT 180 FIXTURES_REQUIRED dog_python_stubs
  ENVIRONMENT "DOG_PY_GEN=${_gen};DOGSERVE=$<TARGET_FILE:dogserve>")

# client/python/dogclient against a dogserve it starts.
add_test(NAME python.dogclient
         COMMAND ${DOG_PYTHON3} ${CMAKE_SOURCE_DIR}/client/python/tests/test_dogclient.py)
set_tests_properties(python.dogclient PROPERTIES
  LABELS python TIMEOUT 120 FIXTURES_REQUIRED dog_python_stubs
  ENVIRONMENT "DOG_PY_GEN=${_gen};DOGSERVE=$<TARGET_FILE:dogserve>;DOG_MAKE_RECORDING=$<TARGET_FILE:dog_make_recording>;PYTHONDONTWRITEBYTECODE=1")
