#ifndef DEMOPLAN_STAGES_INGEST_BAG_LAYOUT_H_
#define DEMOPLAN_STAGES_INGEST_BAG_LAYOUT_H_

// rosbag_storage reads a bag trusting the lengths and offsets the file
// states: a record header's length is allocated as read, an index entry's
// offset is dereferenced inside its chunk without a bound, a chunk's
// uncompressed size is allocated before decompressing. A truncated or
// corrupt bag can so make it read past its buffers or allocate gigabytes.
// Before rosbag_storage opens a bag, CheckBagLayout walks the framing of
// every record it will touch (format 2.0: records of header and data
// lengths, the file header, chunks and their index records, the
// connection and chunk-info records of the index) and refuses, with an
// InputError naming the file and the offset, anything out of bounds or
// inconsistent. It decodes no message: reading them is rosbag_storage's.

#include <cstdint>
#include <string>

namespace demoplan::ingest {

struct BagLayoutLimits {
  // The largest chunk, uncompressed, that may be read into memory.
  std::uint64_t max_chunk_bytes = 256ull << 20;
};

void CheckBagLayout(const std::string& path, const BagLayoutLimits& limits = {});

}  // namespace demoplan::ingest

#endif  // DEMOPLAN_STAGES_INGEST_BAG_LAYOUT_H_
