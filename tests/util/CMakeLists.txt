# dog_test_util: shared test helpers (grid builders). Linked only by tests.
add_library(dog_test_util grid_builder.cc)
target_include_directories(dog_test_util PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(dog_test_util PUBLIC dog_core_grid)
