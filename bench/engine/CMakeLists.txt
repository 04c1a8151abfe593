# Engine benchmarks (DOG_BUILD_BENCHMARKS=ON). Peers in the same run: OpenCV DNN and, when
# Debian's libtorch-dev is installed, LibTorch. See docs/performance.md for the commands.
if(NOT TARGET dog_core_engine)
  return()
endif()
add_executable(engine_bench engine_bench.cc peers.cc peer_libtorch.cc)
target_include_directories(engine_bench PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(engine_bench PRIVATE dog_core_engine benchmark::benchmark opencv_core
                      opencv_dnn absl::strings absl::flat_hash_set)
find_package(Torch CONFIG QUIET)
find_package(OpenMP COMPONENTS CXX QUIET)
if(Torch_FOUND AND OpenMP_CXX_FOUND)
  target_link_libraries(engine_bench PRIVATE ${TORCH_LIBRARIES} OpenMP::OpenMP_CXX)
  target_compile_definitions(engine_bench PRIVATE DOG_BENCH_HAVE_TORCH=1)
  set_source_files_properties(peer_libtorch.cc PROPERTIES COMPILE_OPTIONS "-Wno-deprecated-declarations")
else()
  message(STATUS "engine_bench: LibTorch or OpenMP not found; the LibTorch peer is left out")
endif()
set_target_properties(engine_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
