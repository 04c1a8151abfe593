#include "bench/engine/peers.h"

#include <algorithm>
#include <filesystem>
#include <thread>

#include "absl/strings/str_cat.h"
#include "opencv2/core.hpp"
#include "opencv2/dnn.hpp"

namespace dog::engine::bench {
namespace {

class OpenCvPeer final : public Peer {
 public:
  OpenCvPeer(cv::dnn::Net net, int c, int h, int w) : net_(std::move(net)), c_(c), h_(h), w_(w) {
    for (const auto& name : net_.getUnconnectedOutLayersNames()) names_.push_back(name);
  }
  std::string name() const override { return "opencv-fp32"; }
  absl::Status Run(const float* input, int batch) override {
    try {
      const int sizes[] = {batch, c_, h_, w_};
      cv::Mat blob(4, sizes, CV_32F, const_cast<float*>(input));
      net_.setInput(blob);
      net_.forward(outputs_, names_);
    } catch (const cv::Exception& e) {
      return absl::InternalError(e.what());
    }
    return absl::OkStatus();
  }

 private:
  cv::dnn::Net net_;
  int c_, h_, w_;
  std::vector<cv::String> names_;
  std::vector<cv::Mat> outputs_;
};

}  // namespace

std::vector<std::shared_ptr<Peer>> MakePeers(const std::string& onnx_path, int c, int h, int w) {
  std::vector<std::shared_ptr<Peer>> peers;
  try {
    peers.push_back(std::make_shared<OpenCvPeer>(cv::dnn::readNetFromONNX(onnx_path), c, h, w));
  } catch (const cv::Exception& e) {
    std::fprintf(stderr, "OpenCV cannot read %s: %s\n", onnx_path.c_str(), e.what());
  }
  const auto script = std::filesystem::path(onnx_path).replace_filename("model.pt");
  if (std::filesystem::exists(script)) {
    const int all = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    // LibTorch's default, read before any peer sets a thread count of its own.
    static const int kLibTorchDefault = LibTorchDefaultThreads();
    std::vector<int> thread_counts;
    if (kLibTorchDefault >= 1) thread_counts.push_back(kLibTorchDefault);
    if (all != kLibTorchDefault) thread_counts.push_back(all);
    for (int threads : thread_counts) {
      if (auto p = MakeLibTorchPeer(script.string(), threads, c, h, w)) peers.push_back(p);
    }
  }
  return peers;
}

}  // namespace dog::engine::bench
