#include "tests/server/model_repo.h"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "tests/server/server_fixture.h"
#include "tests/util/grid_builder.h"

namespace dog::server::testing {
namespace {

namespace fs = std::filesystem;

std::string UniqueDir() {
  static std::atomic<int> counter{0};
  return (fs::path(::testing::TempDir()) /
          absl::StrCat("dogserve_repo_", getpid(), "_", counter.fetch_add(1)))
      .string();
}

}  // namespace

ModelRepo::ModelRepo() : dir_(UniqueDir()) {
  std::error_code ec;
  fs::remove_all(dir_, ec);
  fs::create_directories(dir_);
}

ModelRepo::~ModelRepo() {
  std::error_code ec;
  fs::remove_all(dir_, ec);
}

void ModelRepo::Add(const std::string& name, const std::string& version,
                    const std::string& fixture) {
  const fs::path folder = fs::path(dir_) / name / version;
  fs::create_directories(folder);
  const fs::path source = fs::path("tests/fixtures/models") / fixture / "model.onnx";
  ASSERT_TRUE(fs::exists(source)) << source << " (tests run from the source tree)";
  fs::copy_file(source, folder / "model.onnx", fs::copy_options::overwrite_existing);
}

void ModelRepo::AddCorrupt(const std::string& name, const std::string& version) {
  const fs::path folder = fs::path(dir_) / name / version;
  fs::create_directories(folder);
  std::ofstream(folder / "model.onnx") << "this is not an ONNX model";
}

void ModelRepo::Remove(const std::string& name, const std::string& version) {
  std::error_code ec;
  fs::remove_all(fs::path(dir_) / name / version, ec);
}

std::string ModelRepo::Path(const std::string& file) const {
  return (fs::path(dir_) / file).string();
}

void ModelRepo::Write(const std::string& file, const std::string& text) const {
  std::ofstream(Path(file)) << text;
}

ModelSpec Spec(const std::string& name, int max_batch, int max_queue_delay_us, int sessions,
               int queue_size) {
  ModelSpec spec;
  spec.name = name;
  spec.max_batch = max_batch;
  spec.max_queue_delay_us = max_queue_delay_us;
  if (max_queue_delay_us > 0) spec.wait_when_idle = true;
  spec.sessions = sessions;
  spec.queue_size = queue_size;
  return spec;
}

ServerConfig CnnConfig(const ModelRepo& repo, std::vector<ModelSpec> specs) {
  ServerConfig config = TestConfig();
  config.models_dir = repo.dir();
  config.backend = "cpu";
  config.models = std::move(specs);
  return config;
}

Grid FixtureGrid(uint64_t seed) {
  return dog::testing::MakeDemoGrid(kFixtureRows, kFixtureCols, seed);
}

}  // namespace dog::server::testing
