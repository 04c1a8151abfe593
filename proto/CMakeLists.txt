# dog_proto: generated C++ messages and gRPC stubs for dog/v1/*.proto. Nothing else lives here.
set(DOG_PROTO_FILES
  ${CMAKE_CURRENT_SOURCE_DIR}/dog/v1/admin.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/dog/v1/grid.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/dog/v1/ground_truth.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/dog/v1/inference.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/dog/v1/recording.proto)
set(DOG_PROTO_FILES ${DOG_PROTO_FILES} CACHE INTERNAL "wire contract sources")

add_library(dog_proto ${DOG_PROTO_FILES})
target_link_libraries(dog_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
set(_gen ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${_gen})
target_include_directories(dog_proto PUBLIC ${_gen})
protobuf_generate(TARGET dog_proto LANGUAGE cpp IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${_gen})
get_target_property(_grpc_plugin gRPC::grpc_cpp_plugin LOCATION)
protobuf_generate(TARGET dog_proto LANGUAGE grpc GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
                  PLUGIN "protoc-gen-grpc=${_grpc_plugin}" IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${_gen})
# Generated code is not ours to lint.
target_compile_options(dog_proto PRIVATE -w)
