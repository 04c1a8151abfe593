// SharedMemoryFile: what one process writes another reads through the path; files that could
// fault the server's mapping (unsealed, not a memfd) are refused, with the path in the message.
#include "core/io/shared_memory.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstring>
#include <string>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dog::io {
namespace {

using ::testing::HasSubstr;

TEST(SharedMemoryFileTest, OpenByPathSeesTheCreatorsBytesBothWays) {
  absl::StatusOr<SharedMemoryFile> created = SharedMemoryFile::Create("test", 8192);
  ASSERT_TRUE(created.ok()) << created.status();
  EXPECT_EQ(created->size(), 8192u);
  EXPECT_EQ(std::to_integer<int>(created->bytes()[100]), 0);  // zero-filled
  std::memcpy(created->bytes().data() + 4000, "dogserve", 8);
  absl::StatusOr<SharedMemoryFile> opened = SharedMemoryFile::Open(created->path(), 4096 + 8);
  ASSERT_TRUE(opened.ok()) << opened.status();
  EXPECT_EQ(opened->size(), 4096u + 8);
  EXPECT_EQ(std::memcmp(opened->bytes().data() + 4000, "dogserve", 8), 0);
  std::memcpy(opened->bytes().data() + 10, "back", 4);  // the server's answer
  EXPECT_EQ(std::memcmp(created->bytes().data() + 10, "back", 4), 0);
}

TEST(SharedMemoryFileTest, ACreatedFileCannotShrinkOrGrow) {
  absl::StatusOr<SharedMemoryFile> created = SharedMemoryFile::Create("sealed", 4096);
  ASSERT_TRUE(created.ok()) << created.status();
  const int fd = open(created->path().c_str(), O_RDWR);
  ASSERT_GE(fd, 0);
  EXPECT_NE(ftruncate(fd, 1024), 0);  // F_SEAL_SHRINK: no mapping can fault
  EXPECT_EQ(errno, EPERM);
  EXPECT_NE(ftruncate(fd, 1 << 20), 0);
  close(fd);
}

TEST(SharedMemoryFileTest, RefusesAMemfdThatCanShrink) {
  const int fd = memfd_create("unsealed", MFD_CLOEXEC | MFD_ALLOW_SEALING);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(ftruncate(fd, 4096), 0);
  const std::string path = absl::StrCat("/proc/", getpid(), "/fd/", fd);
  absl::StatusOr<SharedMemoryFile> opened = SharedMemoryFile::Open(path, 4096);
  EXPECT_EQ(opened.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(opened.status().message(), HasSubstr("F_SEAL_SHRINK"));
  EXPECT_THAT(opened.status().message(), HasSubstr(path));
  close(fd);
}

TEST(SharedMemoryFileTest, RefusesAFileThatIsNotAMemfd) {
  const std::string path = ::testing::TempDir() + "/not_a_memfd";
  const int fd = open(path.c_str(), O_CREAT | O_RDWR | O_TRUNC, 0600);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(ftruncate(fd, 4096), 0);
  close(fd);
  absl::StatusOr<SharedMemoryFile> opened = SharedMemoryFile::Open(path, 4096);
  EXPECT_EQ(opened.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(opened.status().message(), HasSubstr("not a memfd"));
  unlink(path.c_str());
}

TEST(SharedMemoryFileTest, NamesMissingFilesAndSizesBeyondTheFile) {
  absl::StatusOr<SharedMemoryFile> missing = SharedMemoryFile::Open("/proc/self/fd/999999", 4096);
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(missing.status().message(), HasSubstr("/proc/self/fd/999999"));

  absl::StatusOr<SharedMemoryFile> created = SharedMemoryFile::Create("small", 4096);
  ASSERT_TRUE(created.ok()) << created.status();
  absl::StatusOr<SharedMemoryFile> too_big = SharedMemoryFile::Open(created->path(), 4097);
  EXPECT_EQ(too_big.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(too_big.status().message(), HasSubstr("byte_size: expected at most 4096"));
  EXPECT_EQ(SharedMemoryFile::Open(created->path(), 0).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(SharedMemoryFile::Create("empty", 0).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(SharedMemoryFileTest, MovedFromFilesReleaseNothingTwice) {
  absl::StatusOr<SharedMemoryFile> created = SharedMemoryFile::Create("moved", 4096);
  ASSERT_TRUE(created.ok());
  SharedMemoryFile a = *std::move(created);
  SharedMemoryFile b = std::move(a);
  EXPECT_EQ(a.size(), 0u);  // NOLINT(bugprone-use-after-move): the moved-from state is the test
  EXPECT_EQ(b.size(), 4096u);
  b.bytes()[0] = std::byte{7};
  a = std::move(b);
  EXPECT_EQ(std::to_integer<int>(a.bytes()[0]), 7);
}

}  // namespace
}  // namespace dog::io
