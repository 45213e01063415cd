#include "common/file_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>

namespace demoplan {
namespace {

bool IsDevNull(int fd) {
  struct stat got {}, null {};
  return ::fstat(fd, &got) == 0 && ::stat("/dev/null", &null) == 0 && S_ISCHR(got.st_mode) &&
         got.st_rdev == null.st_rdev;
}

// Closes the standard descriptors named, and puts the originals back after.
class ClosedStandardDescriptors {
 public:
  explicit ClosedStandardDescriptors(std::initializer_list<int> fds) {
    for (int fd : fds) {
      saved_[fd] = ::fcntl(fd, F_DUPFD_CLOEXEC, 10);
      ::close(fd);
    }
  }
  ~ClosedStandardDescriptors() {
    for (int fd = 0; fd <= 2; ++fd) {
      if (saved_[fd] < 0) continue;
      ::dup2(saved_[fd], fd);
      ::close(saved_[fd]);
    }
  }

 private:
  int saved_[3] = {-1, -1, -1};
};

TEST(FileIo, OpenClosedStandardDescriptorsOpensDevNullOnEachClosedOneOnly) {
  struct stat before {};
  ASSERT_EQ(::fstat(1, &before), 0);
  {
    const ClosedStandardDescriptors closed({0, 2});
    ASSERT_EQ(::fcntl(0, F_GETFD), -1);
    ASSERT_EQ(::fcntl(2, F_GETFD), -1);
    OpenClosedStandardDescriptors();
    EXPECT_TRUE(IsDevNull(0));
    EXPECT_TRUE(IsDevNull(2));
    struct stat after {};
    ASSERT_EQ(::fstat(1, &after), 0);
    EXPECT_EQ(after.st_ino, before.st_ino);
    EXPECT_EQ(after.st_dev, before.st_dev);
    // The next descriptor opened is no longer a standard one.
    const int next = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
    EXPECT_GT(next, 2);
    ::close(next);
  }
  EXPECT_NE(::fcntl(2, F_GETFD), -1);
}

TEST(FileIo, OpenClosedStandardDescriptorsWithAllThreeClosed) {
  const ClosedStandardDescriptors closed({0, 1, 2});
  OpenClosedStandardDescriptors();
  EXPECT_TRUE(IsDevNull(0));
  EXPECT_TRUE(IsDevNull(1));
  EXPECT_TRUE(IsDevNull(2));
  EXPECT_EQ(::fcntl(1, F_GETFL) & O_ACCMODE, O_WRONLY);
}

}  // namespace
}  // namespace demoplan
