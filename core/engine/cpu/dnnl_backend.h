// The cpu backend: oneDNN primitives (dnnl_plan.h), fp32 everywhere and bf16 where the CPU has
// native bf16 instructions (AVX512_BF16 or AMX; checked through oneDNN's ISA query). The frame
// path around the network is the host implementation of frame_path.h.
//
// Threads: oneDNN sizes a primitive's work for omp_get_max_threads() of the thread that creates
// it (the model's plans) and our host kernels use the calling thread's OpenMP team
// (OMP_NUM_THREADS, else every core). Libraries that change that count on those threads
// (LibTorch does on its first forward pass) change this backend's speed.
#ifndef DOG_CORE_ENGINE_CPU_DNNL_BACKEND_H_
#define DOG_CORE_ENGINE_CPU_DNNL_BACKEND_H_

#include <memory>

#include "core/engine/backend.h"

namespace dog::engine::cpu {

// Never fails: a CPU is always there. Describe() reports the ISA and the precisions.
std::unique_ptr<Backend> CreateDnnlBackend();

// True when oneDNN runs bf16 natively on this CPU (the choice reported by Describe()).
bool CpuHasNativeBf16();

}  // namespace dog::engine::cpu

#endif  // DOG_CORE_ENGINE_CPU_DNNL_BACKEND_H_
