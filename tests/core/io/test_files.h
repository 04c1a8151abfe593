// Helpers shared by the core/io tests: unique scratch paths and whole-file reads.
#ifndef DOG_TESTS_CORE_IO_TEST_FILES_H_
#define DOG_TESTS_CORE_IO_TEST_FILES_H_

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>

#include "gtest/gtest.h"

namespace dog::io::testing {

// Fixture for tests that write files: each test gets its own scratch folder under the
// GoogleTest temp directory (unique per process and test), removed with the fixture.
class ScratchFiles : public ::testing::Test {
 protected:
  ~ScratchFiles() override {
    std::error_code ignored;  // a test that failed to create the folder leaves nothing to remove
    if (!dir_.empty()) std::filesystem::remove_all(dir_, ignored);
  }

  // A fresh path (not created) in this test's scratch folder.
  std::string ScratchPath(const std::string& name) {
    if (dir_.empty()) {
      const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
      dir_ = ::testing::TempDir() + "dog_io_" + std::to_string(::getpid()) + "_" +
             info->test_suite_name() + "_" + info->name();
      std::filesystem::remove_all(dir_);
      std::filesystem::create_directories(dir_);
    }
    return dir_ + "/" + name;
  }

 private:
  std::string dir_;
};

inline std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

inline void WriteAll(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

inline bool Exists(const std::string& path) { return std::filesystem::exists(path); }

}  // namespace dog::io::testing

#endif  // DOG_TESTS_CORE_IO_TEST_FILES_H_
