# dog_core_engine: ONNX import -> graph -> backends (DESIGN §5).
#   dog_core_engine_base  graph, importer, model description, backend interface, CPU frame path
#   dog_core_engine_cpu   oneDNN backend (only when DOG_HAVE_ONEDNN)
#   dog_core_engine_cuda  cuDNN/cuBLAS backend and frame-path kernels (only when DOG_HAVE_CUDA)
#   dog_core_engine       the registry; links whichever backends were built
if(NOT TARGET onnx_proto)
  message(STATUS "dog_core_engine: ONNX (libonnx-dev) not found; the engine is not built")
  return()
endif()

add_library(dog_core_engine_base
  backend.cc
  frame_path.cc
  graph.cc
  model_description.cc
  onnx_import.cc
  onnx_tensor.cc)
target_include_directories(dog_core_engine_base PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(dog_core_engine_base
  PUBLIC dog_core_grid absl::status absl::statusor
  PRIVATE onnx_proto absl::strings)
# The frame path's selects vectorise only when comparisons may be assumed not to trap (the code
# never reads the floating-point exception flags).
set_source_files_properties(frame_path.cc PROPERTIES COMPILE_OPTIONS "-fno-trapping-math")
# The frame path's row loops run on the calling thread's OpenMP team when OpenMP is there
# (found with oneDNN, whose cpu backend calls them); otherwise on the calling thread.
if(OpenMP_CXX_FOUND)
  target_link_libraries(dog_core_engine_base PRIVATE OpenMP::OpenMP_CXX)
endif()

if(DOG_HAVE_ONEDNN)
  add_subdirectory(cpu)
endif()
if(DOG_HAVE_CUDA AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cuda/CMakeLists.txt)
  add_subdirectory(cuda)
endif()

add_library(dog_core_engine registry.cc)
target_link_libraries(dog_core_engine PUBLIC dog_core_engine_base PRIVATE absl::strings)
if(DOG_HAVE_ONEDNN)
  target_link_libraries(dog_core_engine PRIVATE dog_core_engine_cpu)
  target_compile_definitions(dog_core_engine PRIVATE DOG_HAVE_ONEDNN=1)
endif()
if(TARGET dog_core_engine_cuda)
  target_link_libraries(dog_core_engine PRIVATE dog_core_engine_cuda)
  target_compile_definitions(dog_core_engine PRIVATE DOG_HAVE_CUDA=1)
endif()
