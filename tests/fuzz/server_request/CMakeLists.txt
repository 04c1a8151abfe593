# bytes -> InferenceRequest / StreamRequest -> the server's full handler path, no network.
dog_fuzzer(server_request_fuzzer server_request_fuzzer.cc ${CMAKE_CURRENT_SOURCE_DIR}/corpus
           LIBS dog_server)
