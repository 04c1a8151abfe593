# bytes -> InferenceRequest / StreamRequest -> the server's full handler path, no network. The
# harness serves a CNN fixture model from tests/fixtures/models (hence DOG_SOURCE_DIR).
dog_fuzzer(server_request_fuzzer server_request_fuzzer.cc ${CMAKE_CURRENT_SOURCE_DIR}/corpus
           LIBS dog_server)
target_compile_definitions(server_request_fuzzer PRIVATE DOG_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
