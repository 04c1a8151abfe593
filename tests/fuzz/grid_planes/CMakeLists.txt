# Fuzz target for wire plane decoding + grid validation (see fuzz_grid_planes.cc for the input
# layout). Without DOG_BUILD_FUZZERS it replays corpus/ under CTest.
dog_fuzzer(fuzz_grid_planes fuzz_grid_planes.cc ${CMAKE_CURRENT_SOURCE_DIR}/corpus
           LIBS dog_core_grid)
