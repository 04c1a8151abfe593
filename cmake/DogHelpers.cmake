# dog_test(NAME SOURCES... [LIBS ...] [LABELS ...]): a GoogleTest executable registered with CTest.
function(dog_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gmock GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  include(GoogleTest)
  gtest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                       PROPERTIES LABELS "${ARG_LABELS}" DISCOVERY_TIMEOUT 60)
endfunction()

# dog_fuzzer(NAME SOURCE CORPUS_DIR [LIBS ...]): with DOG_BUILD_FUZZERS a libFuzzer binary;
# otherwise the same entry point linked to a replay driver, and a CTest case that replays the
# committed corpus (so every build checks the corpus still passes).
function(dog_fuzzer name source corpus)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  if(DOG_BUILD_FUZZERS)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests/fuzz/replay_main.cc)
  endif()
  if(DOG_BUILD_FUZZERS)
    add_test(NAME fuzz_replay.${name} COMMAND ${name} -runs=0 ${corpus})
  else()
    add_test(NAME fuzz_replay.${name} COMMAND ${name} ${corpus})
  endif()
  set_tests_properties(fuzz_replay.${name} PROPERTIES LABELS fuzz)
endfunction()
