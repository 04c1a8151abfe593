#include "tests/reliability/reliability_util.h"

#include <cstdlib>
#include <thread>

#include "absl/strings/match.h"
#include "gtest/gtest.h"

namespace dog::server::testing {

v1::Plane* MutablePlane(v1::DogGrid* grid, const std::string& channel) {
  const google::protobuf::FieldDescriptor* field = grid->GetDescriptor()->FindFieldByName(channel);
  EXPECT_NE(field, nullptr) << "dog.v1.DogGrid has no field " << channel;
  if (field == nullptr) return grid->mutable_occ_mass();
  return static_cast<v1::Plane*>(grid->GetReflection()->MutableMessage(grid, field));
}

v1::InferenceRequest PaddedTo(const v1::InferenceRequest& request, std::size_t bytes) {
  v1::InferenceRequest padded = request;
  std::size_t pad = 0;
  // The length prefix of source_id grows with it, so converge in a few steps.
  for (int step = 0; step < 8; ++step) {
    padded.mutable_grid()->set_source_id(std::string(pad, 'p'));
    const std::size_t size = padded.ByteSizeLong();
    if (size == bytes) break;
    pad = size < bytes ? pad + (bytes - size) : pad - (size - bytes);
  }
  return padded;
}

bool WaitForMetric(DogServer& server, const std::string& line, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    if (absl::StrContains(server.metrics().SerializeText(), line)) return true;
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

double MetricValue(DogServer& server, const std::string& name) {
  const std::string text = server.metrics().SerializeText();
  const std::string prefix = "\n" + name + " ";
  const std::size_t at = text.find(prefix);
  if (at == std::string::npos) return -1;
  return std::strtod(text.c_str() + at + prefix.size(), nullptr);
}

}  // namespace dog::server::testing
