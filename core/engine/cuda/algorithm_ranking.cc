#include "core/engine/cuda/algorithm_ranking.h"

#include <algorithm>
#include <map>
#include <utility>

namespace dog::engine::cuda {

std::vector<int> RankAlgorithms(const std::vector<AlgorithmProbe>& probes) {
  std::map<int, std::pair<double, std::size_t>> scores;  // algo -> (score, probes found at)
  for (const AlgorithmProbe& probe : probes) {
    std::map<int, double> fastest;  // per algorithm, over its math types
    for (const FoundAlgorithm& f : probe.found) {
      const auto [it, inserted] = fastest.emplace(f.algo, f.ms);
      if (!inserted) it->second = std::min(it->second, f.ms);
    }
    for (const auto& [algo, ms] : fastest) {
      scores[algo].first += ms / probe.batch;
      ++scores[algo].second;
    }
  }
  std::vector<std::pair<double, int>> ranked;
  for (const auto& [algo, score] : scores) {
    if (score.second == probes.size()) ranked.emplace_back(score.first, algo);
  }
  std::sort(ranked.begin(), ranked.end());
  std::vector<int> out;
  out.reserve(ranked.size());
  for (const auto& [score, algo] : ranked) out.push_back(algo);
  return out;
}

}  // namespace dog::engine::cuda
