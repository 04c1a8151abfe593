# Engine tests: importer and graph units, the host frame path, and the conformance suite
# (every compiled backend x every fixture vs PyTorch references and OpenCV DNN).
if(NOT TARGET dog_core_engine)
  return()
endif()

add_library(dog_engine_test_util npy.cc)
target_include_directories(dog_engine_test_util PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(dog_engine_test_util PUBLIC absl::statusor PRIVATE absl::strings)

dog_test(engine_onnx_import_test SOURCES onnx_import_test.cc model_description_test.cc graph_test.cc
         LIBS dog_core_engine dog_engine_test_util onnx_proto LABELS unit)
dog_test(engine_frame_path_test SOURCES frame_path_test.cc
         LIBS dog_core_engine dog_test_util LABELS unit)

if(DOG_HAVE_ONEDNN)
  dog_test(engine_conformance_test SOURCES conformance_test.cc cpu_backend_test.cc
           LIBS dog_core_engine dog_engine_test_util opencv_core opencv_dnn LABELS conformance)
  target_compile_definitions(engine_conformance_test PRIVATE DOG_CONFORMANCE_BACKENDS="cpu")
  dog_test(engine_cpu_host_kernels_test SOURCES host_kernels_test.cc
           LIBS dog_core_engine_cpu LABELS unit)
endif()
if(TARGET dog_core_engine_cuda)
  dog_test(engine_conformance_gpu_test SOURCES conformance_test.cc
           LIBS dog_core_engine dog_engine_test_util opencv_core opencv_dnn LABELS gpu)
  target_compile_definitions(engine_conformance_gpu_test PRIVATE DOG_CONFORMANCE_BACKENDS="cuda")
  dog_test(engine_cuda_kernels_test SOURCES cuda_kernels_test.cc
           LIBS dog_core_engine dog_core_engine_cuda dog_engine_test_util LABELS gpu)
  # Host code of the cuda backend: runs without a device.
  dog_test(engine_cuda_algorithm_ranking_test SOURCES algorithm_ranking_test.cc
           LIBS dog_core_engine_cuda LABELS unit)
endif()
