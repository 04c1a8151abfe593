# Host-path benchmark of the server's per-frame work outside the network (decode, validation,
# clustering, objects, answer encoding). Built with DOG_BUILD_BENCHMARKS; see docs/performance.md.
add_executable(dog_host_path_bench host_path_bench.cc)
target_include_directories(dog_host_path_bench PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(dog_host_path_bench PRIVATE dog_sim dog_wire dog_proto dog_core_grid
                      dog_core_objects dog_core_baseline dog_server dogctl_tools
                      benchmark::benchmark)
set_target_properties(dog_host_path_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                                                     ${CMAKE_BINARY_DIR}/bench)
