# dog_client: the C++ client library of dog.v1.DogInference (proto + gRPC, and core/io for
# shared-memory regions).
add_library(dog_client dog_client.cc dog_client.h admin_client.cc admin_client.h
            shared_memory_region.cc shared_memory_region.h)
target_link_libraries(dog_client PUBLIC dog_proto dog_core_io gRPC::grpc++ absl::status absl::statusor
                      PRIVATE absl::strings)
target_include_directories(dog_client PUBLIC ${CMAKE_SOURCE_DIR})

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/dogctl/CMakeLists.txt)
  add_subdirectory(dogctl)
endif()
