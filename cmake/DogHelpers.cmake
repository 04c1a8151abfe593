# The area of the calling tests/ folder: its first component below tests/ ("core", "wire",
# "server", "client", "sim", "fuzz", ...). Every test carries it as a CTest label, and the target
# tests_<area> builds all of the area's test executables, so a build can be limited to some
# areas (make test-asan builds and runs core, wire, server and fuzz; docs/reliability.md).
function(dog_test_area out_var)
  file(RELATIVE_PATH _rel ${CMAKE_SOURCE_DIR}/tests ${CMAKE_CURRENT_SOURCE_DIR})
  string(REGEX REPLACE "/.*" "" _area "${_rel}")
  if(_area STREQUAL "" OR _area MATCHES "^\\.\\.")
    set(_area other)
  endif()
  set(${out_var} ${_area} PARENT_SCOPE)
endfunction()

function(dog_test_area_target area target)
  if(NOT TARGET tests_${area})
    add_custom_target(tests_${area})
  endif()
  add_dependencies(tests_${area} ${target})
endfunction()

# dog_test(NAME SOURCES... [LIBS ...] [LABELS ...]): a GoogleTest executable registered with CTest.
function(dog_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gmock GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  dog_test_area(_area)
  dog_test_area_target(${_area} ${name})
  set(_labels ${ARG_LABELS})
  if(NOT _area IN_LIST _labels)
    list(APPEND _labels ${_area})
  endif()
  include(GoogleTest)
  gtest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                       TEST_LIST ${name}_TESTS)
  # gtest_discover_tests flattens list-valued PROPERTIES (LABELS "unit;core" would become the
  # label "unit" and a property "core"), so the labels are set by a file CTest includes after the
  # discovered tests (nothing to set when the executable was not built).
  set(_file ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
  file(WRITE ${_file} "if(${name}_TESTS)\n"
                      "  set_tests_properties(\${${name}_TESTS} PROPERTIES LABELS \"${_labels}\")\n"
                      "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${_file})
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
  dog_test_area_target(fuzz ${name})
endfunction()
