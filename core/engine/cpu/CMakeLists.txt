# dog_core_engine_cpu: the oneDNN backend. oneDNN's C++ API throws dnnl::error; every entry point
# of this library catches it and returns absl::Status.
add_library(dog_core_engine_cpu
  dnnl_backend.cc
  dnnl_plan.cc
  host_kernels.cc)
target_link_libraries(dog_core_engine_cpu
  PUBLIC dog_core_engine_base
  PRIVATE DNNL::dnnl absl::strings absl::synchronization)
if(OpenMP_CXX_FOUND)
  target_link_libraries(dog_core_engine_cpu PRIVATE OpenMP::OpenMP_CXX)
endif()
# The host kernels' selects and clamps vectorise only when comparisons may be assumed not to
# trap (the code never reads the floating-point exception flags).
set_source_files_properties(host_kernels.cc PROPERTIES COMPILE_OPTIONS "-fno-trapping-math;-Wno-unknown-pragmas")
