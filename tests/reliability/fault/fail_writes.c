// An LD_PRELOAD shim that makes the file system fail the way a full or a
// read-only disk does, for the fault-injection tests.
//
//   DEMOPLAN_FAULT=count      count the write calls to files; the count is
//                             written to $DEMOPLAN_FAULT_COUNT_FILE at exit
//   DEMOPLAN_FAULT=enospc:N   write calls from the N-th on fail with ENOSPC
//                             (a disk that fills up stays full)
//   DEMOPLAN_FAULT=erofs      every open for writing, mkdir, rename and
//                             unlink under $DEMOPLAN_FAULT_PREFIX fails with
//                             EROFS
//   DEMOPLAN_FAULT=die-after-rename:N
//                             the process ends as kill -9 would (no exit
//                             handlers, no flush) right after its N-th
//                             successful rename; with N = 0 it counts the
//                             renames into $DEMOPLAN_FAULT_COUNT_FILE
//
// Write calls are write, pwrite, writev and pwritev on descriptors above 2
// (standard output and error are left alone), and fsync of a file.
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/uio.h>
#include <unistd.h>

enum Mode { kOff, kCount, kEnospc, kErofs, kDieAfterRename };
static enum Mode mode = kOff;
static long fail_at = 0;
static atomic_long calls = 0;
static atomic_long renames = 0;
static const char* prefix = "";

__attribute__((constructor)) static void Setup(void) {
  const char* spec = getenv("DEMOPLAN_FAULT");
  if (spec == NULL) return;
  if (strcmp(spec, "count") == 0) mode = kCount;
  if (strncmp(spec, "enospc:", 7) == 0) {
    mode = kEnospc;
    fail_at = atol(spec + 7);
  }
  if (strcmp(spec, "erofs") == 0) mode = kErofs;
  if (strncmp(spec, "die-after-rename:", 17) == 0) {
    mode = kDieAfterRename;
    fail_at = atol(spec + 17);
  }
  const char* p = getenv("DEMOPLAN_FAULT_PREFIX");
  if (p != NULL) prefix = p;
}

__attribute__((destructor)) static void Report(void) {
  const char* file = getenv("DEMOPLAN_FAULT_COUNT_FILE");
  if (file == NULL || !(mode == kCount || (mode == kDieAfterRename && fail_at == 0))) return;
  FILE* out = fopen(file, "w");
  if (out == NULL) return;
  fprintf(out, "%ld\n", (long)atomic_load(mode == kCount ? &calls : &renames));
  fclose(out);
}

// True when this write call is to fail.
static int FailWrite(int fd) {
  if (fd <= 2 || (mode != kCount && mode != kEnospc)) return 0;
  const long n = atomic_fetch_add(&calls, 1) + 1;
  if (mode == kEnospc && n >= fail_at) {
    errno = ENOSPC;
    return 1;
  }
  return 0;
}

static int UnderPrefix(const char* path) {
  if (mode != kErofs || path == NULL) return 0;
  char absolute[4096];
  if (path[0] != '/') {
    if (getcwd(absolute, sizeof absolute - 1) == NULL) return 0;
    strncat(absolute, "/", sizeof absolute - strlen(absolute) - 1);
    strncat(absolute, path, sizeof absolute - strlen(absolute) - 1);
    path = absolute;
  }
  if (strncmp(path, prefix, strlen(prefix)) == 0) {
    errno = EROFS;
    return 1;
  }
  return 0;
}

#define REAL(name)                           \
  static __typeof__(&name) real = NULL;      \
  if (real == NULL) real = (__typeof__(&name))dlsym(RTLD_NEXT, #name)

ssize_t write(int fd, const void* buffer, size_t size) {
  REAL(write);
  if (FailWrite(fd)) return -1;
  return real(fd, buffer, size);
}
ssize_t pwrite(int fd, const void* buffer, size_t size, off_t offset) {
  REAL(pwrite);
  if (FailWrite(fd)) return -1;
  return real(fd, buffer, size, offset);
}
ssize_t pwrite64(int fd, const void* buffer, size_t size, off_t offset) {
  REAL(pwrite64);
  if (FailWrite(fd)) return -1;
  return real(fd, buffer, size, offset);
}
ssize_t writev(int fd, const struct iovec* iov, int count) {
  REAL(writev);
  if (FailWrite(fd)) return -1;
  return real(fd, iov, count);
}
ssize_t pwritev(int fd, const struct iovec* iov, int count, off_t offset) {
  REAL(pwritev);
  if (FailWrite(fd)) return -1;
  return real(fd, iov, count, offset);
}
int fsync(int fd) {
  REAL(fsync);
  // A folder's fsync (after a rename) writes no data of its own.
  struct stat st;
  if (fstat(fd, &st) == 0 && S_ISDIR(st.st_mode)) return real(fd);
  if (FailWrite(fd)) return -1;
  return real(fd);
}

static int Writes(int flags) { return (flags & (O_WRONLY | O_RDWR | O_CREAT | O_TRUNC)) != 0; }

// open and open64 take a mode only when they create.
static int Open(int (*real)(const char*, int, ...), const char* path, int flags, va_list args) {
  const mode_t m = (flags & (O_CREAT | O_TMPFILE)) ? va_arg(args, mode_t) : 0;
  if (Writes(flags) && UnderPrefix(path)) return -1;
  return real(path, flags, m);
}
int open(const char* path, int flags, ...) {
  REAL(open);
  va_list args;
  va_start(args, flags);
  const int fd = Open(real, path, flags, args);
  va_end(args);
  return fd;
}
int open64(const char* path, int flags, ...) {
  REAL(open64);
  va_list args;
  va_start(args, flags);
  const int fd = Open(real, path, flags, args);
  va_end(args);
  return fd;
}
FILE* fopen(const char* path, const char* how) {
  REAL(fopen);
  if (strpbrk(how, "wa+") != NULL && UnderPrefix(path)) return NULL;
  return real(path, how);
}
FILE* fopen64(const char* path, const char* how) {
  REAL(fopen64);
  if (strpbrk(how, "wa+") != NULL && UnderPrefix(path)) return NULL;
  return real(path, how);
}
int mkdir(const char* path, mode_t m) {
  REAL(mkdir);
  if (UnderPrefix(path)) return -1;
  return real(path, m);
}
int rename(const char* from, const char* to) {
  REAL(rename);
  if (UnderPrefix(from) || UnderPrefix(to)) return -1;
  const int result = real(from, to);
  if (result == 0 && mode == kDieAfterRename && atomic_fetch_add(&renames, 1) + 1 == fail_at) _exit(137);
  return result;
}
int unlink(const char* path) {
  REAL(unlink);
  if (UnderPrefix(path)) return -1;
  return real(path);
}
int remove(const char* path) {
  REAL(remove);
  if (UnderPrefix(path)) return -1;
  return real(path);
}
int rmdir(const char* path) {
  REAL(rmdir);
  if (UnderPrefix(path)) return -1;
  return real(path);
}
