# Simulator throughput benchmark (a timing executable: it reports a per-stage split, which a
# Google Benchmark loop would hide). Built with DOG_BUILD_BENCHMARKS.
add_executable(dog_sim_bench sim_bench.cc)
target_link_libraries(dog_sim_bench PRIVATE dog_sim absl::strings absl::str_format)
set_target_properties(dog_sim_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
