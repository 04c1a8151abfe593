// Ranking of cuDNN convolution algorithms from Find results at several batch sizes. Pure host
// code (no CUDA types), so that the rule is tested without a device.
#ifndef DOG_CORE_ENGINE_CUDA_ALGORITHM_RANKING_H_
#define DOG_CORE_ENGINE_CUDA_ALGORITHM_RANKING_H_

#include <vector>

namespace dog::engine::cuda {

// One successful entry of a cudnnFind*AlgorithmEx result: the algorithm and its time in ms at
// the probe's batch size. cuDNN lists an algorithm once per math type it tried (tensor-op and
// default), so one probe may hold the same algorithm more than once.
struct FoundAlgorithm {
  int algo = 0;
  double ms = 0;
};

// What cuDNN found at one batch size.
struct AlgorithmProbe {
  int batch = 1;
  std::vector<FoundAlgorithm> found;
};

// The algorithms found at every probe, best first by the sum over probes of the algorithm's
// fastest per-frame time (ms / batch) at that probe; ties keep the lower algorithm number first.
// An algorithm missing at any probe is left out: the choice must run at every batch size.
std::vector<int> RankAlgorithms(const std::vector<AlgorithmProbe>& probes);

}  // namespace dog::engine::cuda

#endif  // DOG_CORE_ENGINE_CUDA_ALGORITHM_RANKING_H_
