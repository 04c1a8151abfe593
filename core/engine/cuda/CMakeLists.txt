# dog_core_engine_cuda: cuDNN backend and frame-path kernels. frame_kernels.cu is compiled with
# --fmad=false so that its encoding is bit-identical to core/grid/encoding.cc.
add_library(dog_core_engine_cuda
  algorithm_ranking.cc
  cublas_library.cc
  cuda_backend.cc
  cuda_model.cc
  cuda_conv_plan.cc
  cuda_session.cc
  frame_kernels.cu
  network_kernels.cu)
target_link_libraries(dog_core_engine_cuda
  PUBLIC dog_core_engine_base dog_cudnn
  PRIVATE absl::strings ${CMAKE_DL_LIBS})
set_source_files_properties(frame_kernels.cu PROPERTIES COMPILE_OPTIONS "--fmad=false")
# CMake 3.25 has no CUDA20 dialect flag for nvcc; the kernels need only C++17.
set_target_properties(dog_core_engine_cuda PROPERTIES CUDA_SEPARABLE_COMPILATION OFF CUDA_STANDARD 17)
