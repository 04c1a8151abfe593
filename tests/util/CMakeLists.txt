# dog_test_util: shared test helpers (grid builders). Linked only by tests.
add_library(dog_test_util grid_builder.cc)
target_include_directories(dog_test_util PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(dog_test_util PUBLIC dog_core_grid)

# Largest-allocation probe: its object replaces the global operator new of the test executable
# that links it (an OBJECT library, so the replacement is always linked in).
add_library(dog_test_largest_allocation OBJECT largest_allocation.cc)
target_include_directories(dog_test_largest_allocation PUBLIC ${CMAKE_SOURCE_DIR})

dog_test(test_util_grid_builder_test SOURCES grid_builder_test.cc LIBS dog_test_util LABELS unit)

# Recording generator built on the grid builder (needs the wire and dogctl libraries).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/make_recording/CMakeLists.txt AND TARGET dog_wire
   AND TARGET dogctl_support)
  add_subdirectory(make_recording)
endif()
