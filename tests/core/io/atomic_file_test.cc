#include "core/io/atomic_file.h"

#include <string>

#include "gtest/gtest.h"
#include "tests/core/io/test_files.h"

namespace dog::io {
namespace {

using ::dog::io::testing::Exists;
using ::dog::io::testing::ReadAll;

class AtomicFileTest : public ::dog::io::testing::ScratchFiles {};

TEST_F(AtomicFileTest, AppearsOnlyOnCommit) {
  const std::string path = ScratchPath("a.bin");
  absl::StatusOr<AtomicFile> file = AtomicFile::Create(path);
  ASSERT_TRUE(file.ok()) << file.status();
  EXPECT_EQ(file->partial_path(), path + ".partial");
  ASSERT_TRUE(file->Write("hello ").ok());
  ASSERT_TRUE(file->Write("world").ok());
  EXPECT_FALSE(Exists(path));
  ASSERT_TRUE(file->Commit().ok());
  EXPECT_EQ(ReadAll(path), "hello world");
  EXPECT_FALSE(Exists(path + ".partial"));
  EXPECT_EQ(file->Write("x").code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(file->Commit().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(ReadAll(path), "hello world");
}

TEST_F(AtomicFileTest, UncommittedFileIsRemoved) {
  const std::string path = ScratchPath("b.bin");
  {
    absl::StatusOr<AtomicFile> file = AtomicFile::Create(path);
    ASSERT_TRUE(file.ok());
    ASSERT_TRUE(file->Write("data").ok());
    EXPECT_TRUE(Exists(path + ".partial"));
  }
  EXPECT_FALSE(Exists(path));
  EXPECT_FALSE(Exists(path + ".partial"));
}

TEST_F(AtomicFileTest, MoveAssignmentAbandonsTheOverwrittenFile) {
  const std::string first = ScratchPath("first.bin");
  const std::string second = ScratchPath("second.bin");
  absl::StatusOr<AtomicFile> a = AtomicFile::Create(first);
  absl::StatusOr<AtomicFile> b = AtomicFile::Create(second);
  ASSERT_TRUE(a.ok() && b.ok());
  *a = std::move(*b);
  EXPECT_FALSE(Exists(first + ".partial"));
  ASSERT_TRUE(a->Commit().ok());
  EXPECT_TRUE(Exists(second));
  EXPECT_FALSE(Exists(first));
  EXPECT_EQ(b->Write("x").code(), absl::StatusCode::kFailedPrecondition);
}

TEST_F(AtomicFileTest, ErrorsNameThePath) {
  const std::string path = ScratchPath("dir") + "/missing/c.bin";
  absl::StatusOr<AtomicFile> file = AtomicFile::Create(path);
  EXPECT_EQ(file.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(file.status().message().find("missing/c.bin.partial"), std::string::npos)
      << file.status();
  EXPECT_EQ(AtomicFile::Create("").status().code(), absl::StatusCode::kInvalidArgument);
}

TEST_F(AtomicFileTest, WriteFileAtomicReplacesWholeOrNotAtAll) {
  const std::string path = ScratchPath("whole.bin");
  ASSERT_TRUE(WriteFileAtomic(path, "first version").ok());
  ASSERT_TRUE(WriteFileAtomic(path, "second").ok());
  EXPECT_EQ(ReadAll(path), "second");
  EXPECT_FALSE(Exists(path + ".partial"));
  const std::string missing = ScratchPath("nodir") + "/missing/d.bin";
  const absl::Status s = WriteFileAtomic(missing, "data");
  EXPECT_EQ(s.code(), absl::StatusCode::kNotFound);
  EXPECT_NE(std::string(s.message()).find(missing), std::string::npos) << s;
  EXPECT_FALSE(Exists(missing));
}

}  // namespace
}  // namespace dog::io
