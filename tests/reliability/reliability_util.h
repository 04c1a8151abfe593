// Helpers of the reliability tests: wire planes by channel name, requests padded to an exact
// serialized size, bounded waits on the server's metrics text.
#ifndef DOG_TESTS_RELIABILITY_RELIABILITY_UTIL_H_
#define DOG_TESTS_RELIABILITY_RELIABILITY_UTIL_H_

#include <chrono>
#include <cstddef>
#include <string>

#include "dog/v1/grid.pb.h"
#include "dog/v1/inference.pb.h"
#include "server/dog_server.h"

namespace dog::server::testing {

// The plane field `channel` ("occ_mass", "vel_x", …) of `grid`.
v1::Plane* MutablePlane(v1::DogGrid* grid, const std::string& channel);

// `request` with grid.source_id padded so that the serialized request is exactly `bytes` long.
v1::InferenceRequest PaddedTo(const v1::InferenceRequest& request, std::size_t bytes);

// Polls the server's metrics text until it contains `line` (true) or `timeout` passes (false).
bool WaitForMetric(DogServer& server, const std::string& line,
                   std::chrono::milliseconds timeout = std::chrono::milliseconds(10000));

// The value of an unlabelled gauge or counter `name` in the server's metrics text; -1 if absent.
double MetricValue(DogServer& server, const std::string& name);

}  // namespace dog::server::testing

#endif  // DOG_TESTS_RELIABILITY_RELIABILITY_UTIL_H_
