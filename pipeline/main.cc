#include <malloc.h>

#include <cstring>

#include "pipeline/cli.h"
#include "pipeline/huge_pages.h"

namespace {

// The commands that hold the large arrays huge pages are for; the others
// are done in less time than the restart's second loading (about 45 ms).
bool Computes(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (argv[i][0] == '-') continue;
    return std::strcmp(argv[i], "run") == 0 || std::strcmp(argv[i], "stage") == 0 ||
           std::strcmp(argv[i], "assess") == 0;
  }
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  if (Computes(argc, argv)) demoplan::RestartWithHugePages(argv);
  // Blocks of up to 32 MiB (artifact arrays, HDF5 file images, eigensolver
  // and geodesic row blocks) come from the heap, and the heap keeps what is
  // freed for the next: by default each such block is a fresh mapping whose
  // every page faults and is zeroed, which costs more than the data it
  // holds takes to write (most of all on a virtual machine). Larger blocks
  // (geodesic matrices) are still mapped and returned on their own.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  return demoplan::RunCommandLine(argc, argv);
}
