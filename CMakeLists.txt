cmake_minimum_required(VERSION 3.25)
project(dogserve VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# AUTO: use when found. ON: required, configuration fails when missing. OFF: never.
set(DOG_WITH_CUDA AUTO CACHE STRING "Build the CUDA backend (AUTO, ON, OFF)")
set(DOG_WITH_ONEDNN AUTO CACHE STRING "Build the oneDNN CPU backend (AUTO, ON, OFF)")
set_property(CACHE DOG_WITH_CUDA PROPERTY STRINGS AUTO ON OFF)
set_property(CACHE DOG_WITH_ONEDNN PROPERTY STRINGS AUTO ON OFF)
option(DOG_BUILD_TESTS "Build the tests" ON)
option(DOG_BUILD_BENCHMARKS "Build the benchmarks" OFF)
option(DOG_BUILD_FUZZERS "Build libFuzzer targets (needs clang); otherwise fuzz targets build as corpus replayers" OFF)
set(DOG_SANITIZE "" CACHE STRING "Sanitizers: '', 'address,undefined' or 'thread'")
set(DOG_TSAN_LIBRARY_DIR "" CACHE PATH
    "With DOG_SANITIZE=thread: abseil and gRPC built with TSan (scripts/build-tsan-grpc.sh)")

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(DogDependencies)
include(DogHelpers)

if(DOG_SANITIZE)
  add_compile_options(-fsanitize=${DOG_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${DOG_SANITIZE})
endif()
# The TSan-built abseil and gRPC replace Debian's in this build's binaries only: their folder
# goes into each binary's DT_RPATH (searched before the system's folders, also for the libraries
# the binary loads), not into LD_LIBRARY_PATH, which would also reach Python's grpcio in the
# tests, which is not built for TSan.
if(DOG_TSAN_LIBRARY_DIR)
  if(NOT DOG_SANITIZE STREQUAL "thread")
    message(FATAL_ERROR "DOG_TSAN_LIBRARY_DIR needs DOG_SANITIZE=thread")
  endif()
  add_link_options(-Wl,--disable-new-dtags -Wl,-rpath,${DOG_TSAN_LIBRARY_DIR})
endif()
# Fuzzing: every object file carries libFuzzer's coverage instrumentation, so a fuzz target sees
# the edges of the library code it drives, not only those of its own file; the fuzz executables
# link the libFuzzer driver (dog_fuzzer() in cmake/DogHelpers.cmake).
if(DOG_BUILD_FUZZERS)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

add_subdirectory(proto)
add_subdirectory(core)
foreach(dir wire sim server client deploy)
  if(EXISTS ${CMAKE_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

if(DOG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Engine benchmarks (other areas add their bench/ folders from their own CMakeLists).
if(DOG_BUILD_BENCHMARKS AND EXISTS ${CMAKE_SOURCE_DIR}/bench/engine/CMakeLists.txt)
  add_subdirectory(bench/engine)
endif()

message(STATUS "dogserve: CUDA backend ${DOG_HAVE_CUDA}, oneDNN backend ${DOG_HAVE_ONEDNN}, "
               "tests ${DOG_BUILD_TESTS}, benchmarks ${DOG_BUILD_BENCHMARKS}, fuzzers ${DOG_BUILD_FUZZERS}")
