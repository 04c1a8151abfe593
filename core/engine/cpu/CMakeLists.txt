# dog_core_engine_cpu: the oneDNN backend. oneDNN's C++ API throws dnnl::error; every entry point
# of this library catches it and returns absl::Status.
add_library(dog_core_engine_cpu
  dnnl_backend.cc
  dnnl_plan.cc)
target_link_libraries(dog_core_engine_cpu
  PUBLIC dog_core_engine_base
  PRIVATE DNNL::dnnl absl::strings absl::synchronization)
