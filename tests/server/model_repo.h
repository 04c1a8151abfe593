// A model repository for server tests: a temporary <dir>/<name>/<version>/model.onnx tree built
// from the engine's fixture models (tests/fixtures/models/<fixture>/model.onnx, 60 x 90 grids,
// random weights), removed again by the destructor. Tests run from the source tree (CTest's
// working directory).
#ifndef DOG_TESTS_SERVER_MODEL_REPO_H_
#define DOG_TESTS_SERVER_MODEL_REPO_H_

#include <string>
#include <vector>

#include "core/grid/grid.h"
#include "server/config.h"

namespace dog::server::testing {

inline constexpr int kFixtureRows = 60;
inline constexpr int kFixtureCols = 90;

class ModelRepo {
 public:
  ModelRepo();   // a fresh, empty folder under ::testing::TempDir()
  ~ModelRepo();  // removes it

  ModelRepo(const ModelRepo&) = delete;
  ModelRepo& operator=(const ModelRepo&) = delete;

  // Copies the fixture's model.onnx to <dir>/<name>/<version>/model.onnx.
  void Add(const std::string& name, const std::string& version, const std::string& fixture);
  // Writes a model.onnx that is not an ONNX file.
  void AddCorrupt(const std::string& name, const std::string& version);
  void Remove(const std::string& name, const std::string& version);

  const std::string& dir() const { return dir_; }
  // A file path inside the repository folder (for token files, certificates, configs).
  std::string Path(const std::string& file) const;
  void Write(const std::string& file, const std::string& text) const;

 private:
  std::string dir_;
};

// A models: entry with overrides. A test that gives a queue delay means the queue to wait it out
// (it tests batching or what happens in the queue), so such an entry also sets wait-when-idle;
// reset it to test the idle rule.
ModelSpec Spec(const std::string& name, int max_batch = 4, int max_queue_delay_us = 0,
               int sessions = 1, int queue_size = 64);

// TestConfig() serving `specs` from `repo` on the cpu backend.
ServerConfig CnnConfig(const ModelRepo& repo, std::vector<ModelSpec> specs);

// A demo scene of the fixture size (moving, static and clutter boxes, noise).
Grid FixtureGrid(uint64_t seed);

}  // namespace dog::server::testing

#endif  // DOG_TESTS_SERVER_MODEL_REPO_H_
