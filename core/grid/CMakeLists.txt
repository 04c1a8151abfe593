# dog_core_grid: the in-memory DOG frame, wire plane codecs, validation, derived quantities and
# the thesis' CNN input encodings. Depends on abseil only.
add_library(dog_core_grid
  derived.cc
  encoding.cc
  grid.cc
  plane_codec.cc
  validate.cc)
target_include_directories(dog_core_grid PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(dog_core_grid PUBLIC absl::status absl::statusor PRIVATE absl::strings)
# Lets the per-plane loops (half conversion, encodings, Mahalanobis) vectorise. Neither flag
# changes a computed value: nothing here reads errno or the floating-point exception flags.
# The code relies on the default rounding mode and no flush-to-zero (no -ffast-math). No fused
# multiply-add contraction: the AVX2/AVX-512 clones of the encoding (vector_clones.h) must give
# the same bits as the scalar EncodeCell that every other implementation follows.
target_compile_options(dog_core_grid PRIVATE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-math-errno -fno-trapping-math -ffp-contract=off>)
