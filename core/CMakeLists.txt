# The domain library, one target per folder. No gRPC, protobuf or Prometheus here (DESIGN §3).
foreach(dir grid baseline objects io eval engine)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
