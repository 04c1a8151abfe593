// DOG_VECTOR_CLONES marks a function whose loops are compiled once per x86 instruction set
// (AVX-512, AVX2 and the baseline SSE2); the dynamic loader picks the clone for the running CPU
// when the program starts. For host loops the compiler vectorises (grid encodings, the engine's
// frame path and host kernels).
//
// Not under ThreadSanitizer: the clone resolver (an ifunc) runs while the loader relocates the
// program, before the TSan runtime is set up, and its instrumented code crashes there; a TSan
// build gets the baseline clone only.
#ifndef DOG_CORE_GRID_VECTOR_CLONES_H_
#define DOG_CORE_GRID_VECTOR_CLONES_H_

#if defined(__SANITIZE_THREAD__)
#define DOG_VECTOR_CLONES
#else
#define DOG_VECTOR_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#endif

#endif  // DOG_CORE_GRID_VECTOR_CLONES_H_
