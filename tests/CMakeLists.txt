# Tests mirror the source tree; each folder owns its CMakeLists.txt.
foreach(dir util core/grid core/baseline core/objects core/io core/eval core/engine wire sim
            server client e2e python training deploy
            reliability)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
file(GLOB _fuzz_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/*)
foreach(dir ${_fuzz_dirs})
  if(EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
