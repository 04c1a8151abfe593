// Helpers shared by the core/io tests: unique scratch paths and whole-file reads.
#ifndef DOG_TESTS_CORE_IO_TEST_FILES_H_
#define DOG_TESTS_CORE_IO_TEST_FILES_H_

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "gtest/gtest.h"

namespace dog::io::testing {

// A fresh path (not created) under the GoogleTest temp directory, unique per process and name.
inline std::string ScratchPath(const std::string& name) {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string dir = ::testing::TempDir() + "dog_io_" + std::to_string(::getpid()) + "_" +
                          info->test_suite_name() + "_" + info->name();
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/" + name;
  std::filesystem::remove(path);
  std::filesystem::remove(path + ".partial");
  return path;
}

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
