#include "stages/ingest/bag_layout.h"

#include <bzlib.h>
#include <fcntl.h>
#include <roslz4/lz4s.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <functional>
#include <map>
#include <set>
#include <vector>

#include "common/error.h"
#include "common/file_io.h"

namespace demoplan::ingest {
namespace {

// The record operations of bag format 2.0 (ROS wiki, "Bags/Format/2.0").
constexpr std::uint8_t kOpMessageDefinition = 0x01;  // format 1.2; skipped as rosbag does
constexpr std::uint8_t kOpMessageData = 0x02;
constexpr std::uint8_t kOpFileHeader = 0x03;
constexpr std::uint8_t kOpIndexData = 0x04;
constexpr std::uint8_t kOpChunk = 0x05;
constexpr std::uint8_t kOpChunkInfo = 0x06;
constexpr std::uint8_t kOpConnection = 0x07;

const char kVersionLine[] = "#ROSBAG V2.0\n";
constexpr std::uint64_t kVersionLength = sizeof(kVersionLine) - 1;

// Reads `n` bytes at `pos` of whatever holds the records (the file, a
// chunk); the caller has checked that they lie inside it.
using ReadAt = std::function<void(std::uint64_t pos, std::size_t n, char* out)>;

struct Record {
  std::uint64_t pos = 0;
  std::map<std::string, std::string> fields;
  std::uint64_t data_pos = 0;
  std::uint32_t data_len = 0;
  std::uint64_t end() const { return data_pos + data_len; }
};

class LayoutError {
 public:
  LayoutError(std::string path, std::string in) : path_(std::move(path)), in_(std::move(in)) {}
  [[noreturn]] void Fail(std::uint64_t pos, const std::string& problem) const {
    throw InputError(path_, "not a readable ROS bag: " + problem + " (" + in_ + "offset " +
                                std::to_string(pos) + ")");
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::string in_;  // "" for the file, "chunk at offset N, " inside a chunk
};

std::uint32_t U32(const char* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);  // bags are little-endian, as is every platform demoplan builds on
  return v;
}

// The header fields of `size` bytes: each a 4-byte length, then name=value.
std::map<std::string, std::string> ParseFields(const std::string& bytes, const LayoutError& error,
                                               std::uint64_t pos) {
  std::map<std::string, std::string> fields;
  std::size_t p = 0;
  while (p < bytes.size()) {
    if (bytes.size() - p < 4) error.Fail(pos, "a header field's length is cut off");
    const std::uint32_t len = U32(bytes.data() + p);
    p += 4;
    if (len > bytes.size() - p) error.Fail(pos, "a header field runs past its header");
    const std::string field = bytes.substr(p, len);
    p += len;
    const std::size_t eq = field.find('=');
    if (eq == std::string::npos) error.Fail(pos, "a header field has no '='");
    fields.emplace(field.substr(0, eq), field.substr(eq + 1));
  }
  return fields;
}

// The record at `pos` of a space of `size` bytes: header length, header,
// data length, data, all inside the space.
Record ParseRecord(const ReadAt& read, std::uint64_t size, std::uint64_t pos,
                   const LayoutError& error) {
  Record r;
  r.pos = pos;
  char len[4];
  if (pos > size || size - pos < 4) error.Fail(pos, "a record is cut off (the file is truncated?)");
  read(pos, 4, len);
  const std::uint32_t header_len = U32(len);
  if (header_len > size - pos - 4) {
    error.Fail(pos, "a record's header of " + ByteSize(header_len) + " runs past the end");
  }
  std::string header(header_len, '\0');
  read(pos + 4, header_len, header.data());
  r.fields = ParseFields(header, error, pos);
  const std::uint64_t data_len_pos = pos + 4 + header_len;
  if (size - data_len_pos < 4) error.Fail(pos, "a record's data length is cut off");
  read(data_len_pos, 4, len);
  r.data_len = U32(len);
  r.data_pos = data_len_pos + 4;
  if (r.data_len > size - r.data_pos) {
    error.Fail(pos, "a record's data of " + ByteSize(r.data_len) +
                        " runs past the end (the file is truncated?)");
  }
  return r;
}

const std::string& Field(const Record& r, const char* name, const LayoutError& error) {
  const auto it = r.fields.find(name);
  if (it == r.fields.end()) error.Fail(r.pos, std::string("a record lacks its '") + name + "' field");
  return it->second;
}

template <class T>
T Number(const Record& r, const char* name, const LayoutError& error) {
  const std::string& v = Field(r, name, error);
  if (v.size() != sizeof(T)) {
    error.Fail(r.pos, std::string("field '") + name + "' has " + std::to_string(v.size()) +
                          " bytes, expected " + std::to_string(sizeof(T)));
  }
  T out;
  std::memcpy(&out, v.data(), sizeof(T));
  return out;
}

std::uint8_t Op(const Record& r, const LayoutError& error) {
  return Number<std::uint8_t>(r, "op", error);
}

class File {
 public:
  explicit File(const std::string& path) : fd_(::open(path.c_str(), O_RDONLY | O_NONBLOCK)) {
    if (fd_ < 0) throw InputError(path, "cannot open: " + SystemReason(errno));
    const off_t end = ::lseek(fd_, 0, SEEK_END);
    if (end < 0) throw InputError(path, "cannot read: " + SystemReason(errno));
    size_ = static_cast<std::uint64_t>(end);
    path_ = path;
  }
  ~File() { ::close(fd_); }
  File(const File&) = delete;
  File& operator=(const File&) = delete;
  std::uint64_t size() const { return size_; }
  void Read(std::uint64_t pos, std::size_t n, char* out) const {
    std::size_t done = 0;
    while (done < n) {
      const ssize_t got = ::pread(fd_, out + done, n - done, static_cast<off_t>(pos + done));
      if (got <= 0) throw InputError(path_, "cannot read at offset " + std::to_string(pos + done));
      done += static_cast<std::size_t>(got);
    }
  }

 private:
  int fd_;
  std::uint64_t size_ = 0;
  std::string path_;
};

struct IndexEntry {
  std::uint32_t connection = 0, offset = 0;
};

struct Chunk {
  Record record;
  std::string compression;
  std::uint32_t size = 0;  // uncompressed
  std::vector<Record> indexes;  // the index records that follow it
};

// Checks the records inside one chunk: every index entry must point at a
// record from which consecutive connection records lead to a message
// record, all inside the chunk.
void CheckChunkRecords(const std::string& bytes, const Chunk& chunk,
                       const std::vector<IndexEntry>& entries,
                       const std::set<std::uint32_t>& connections, const std::string& path) {
  const LayoutError error(path, "chunk at offset " + std::to_string(chunk.record.pos) + ", ");
  const ReadAt read = [&bytes](std::uint64_t pos, std::size_t n, char* out) {
    std::memcpy(out, bytes.data() + pos, n);
  };
  std::map<std::uint64_t, std::uint8_t> op_at;
  for (std::uint64_t pos = 0; pos < bytes.size();) {
    const Record r = ParseRecord(read, bytes.size(), pos, error);
    const std::uint8_t op = Op(r, error);
    if (op == kOpMessageData) {
      const auto connection = Number<std::uint32_t>(r, "conn", error);
      Number<std::uint64_t>(r, "time", error);
      if (!connections.count(connection)) {
        error.Fail(pos, "a message names connection " + std::to_string(connection) +
                            ", which the index does not list");
      }
    } else if (op == kOpConnection) {
      Number<std::uint32_t>(r, "conn", error);
      Field(r, "topic", error);
      std::string header(r.data_len, '\0');
      read(r.data_pos, r.data_len, header.data());
      ParseFields(header, error, pos);
    } else if (op != kOpMessageDefinition) {
      error.Fail(pos, "unexpected record (op " + std::to_string(op) + ") inside a chunk");
    }
    op_at[pos] = op;
    pos = r.end();
  }
  for (const IndexEntry& e : entries) {
    auto it = op_at.find(e.offset);
    if (it == op_at.end()) {
      error.Fail(e.offset, "an index entry points at no record of its chunk");
    }
    while (it != op_at.end() && it->second != kOpMessageData) ++it;
    if (it == op_at.end()) error.Fail(e.offset, "an index entry leads to no message");
  }
}

std::string ChunkBytes(const File& file, const Chunk& chunk, const BagLayoutLimits& limits,
                       const std::string& path) {
  const LayoutError error(path, "");
  const Record& r = chunk.record;
  if (chunk.size > limits.max_chunk_bytes) {
    error.Fail(r.pos, "a chunk declares " + ByteSize(chunk.size) + " uncompressed, more than the " +
                          ByteSize(limits.max_chunk_bytes) + " demoplan reads at once");
  }
  std::string stored(r.data_len, '\0');
  file.Read(r.data_pos, r.data_len, stored.data());
  if (chunk.compression == "none") {
    if (chunk.size != r.data_len) {
      error.Fail(r.pos, "an uncompressed chunk declares " + std::to_string(chunk.size) +
                            " bytes and holds " + std::to_string(r.data_len));
    }
    return stored;
  }
  std::string bytes(chunk.size, '\0');
  unsigned int produced = chunk.size;
  int status = 0;
  if (chunk.compression == "bz2") {
    status = BZ2_bzBuffToBuffDecompress(bytes.data(), &produced, stored.data(), r.data_len, 0, 0);
    if (status != BZ_OK) error.Fail(r.pos, "a bz2 chunk does not decompress (error " +
                                               std::to_string(status) + ")");
  } else if (chunk.compression == "lz4") {
    status = roslz4_buffToBuffDecompress(stored.data(), r.data_len, bytes.data(), &produced);
    if (status != ROSLZ4_OK) error.Fail(r.pos, "an lz4 chunk does not decompress (error " +
                                                   std::to_string(status) + ")");
  } else {
    error.Fail(r.pos, "a chunk has unknown compression '" + Excerpt(chunk.compression) + "'");
  }
  if (produced != chunk.size) {
    error.Fail(r.pos, "a chunk declares " + std::to_string(chunk.size) +
                          " bytes uncompressed and decompresses to " + std::to_string(produced));
  }
  return bytes;
}

// The version line: format 2.0, or an error that says how to convert.
void CheckVersionLine(const File& file, const std::string& path) {
  char head[kVersionLength] = {};
  const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(file.size(), kVersionLength));
  file.Read(0, n, head);
  const std::string start(head, n);
  if (start == kVersionLine) return;
  if (start.rfind("#ROSBAG V", 0) == 0 && n == kVersionLength) {
    throw InputError(path, "is a ROS bag of format " + Excerpt(start.substr(9, 3)) +
                               "; demoplan reads format 2.0 (ROS since 2010: `rosbag fix` "
                               "or a re-recording converts older bags)");
  }
  throw InputError(path, "not a ROS bag (it does not start with \"#ROSBAG V2.0\")");
}

// The file header: where the index is, how many connections and chunks.
struct BagHeader {
  std::uint64_t end = 0;  // of the header record
  std::uint64_t index_pos = 0;
  std::uint32_t connection_count = 0, chunk_count = 0;
};

BagHeader ReadFileHeader(const ReadAt& read, std::uint64_t file_size, const LayoutError& error) {
  const std::string& path = error.path();
  const Record header = ParseRecord(read, file_size, kVersionLength, error);
  if (Op(header, error) != kOpFileHeader) error.Fail(header.pos, "the first record is not the file header");
  BagHeader out;
  out.end = header.end();
  out.index_pos = Number<std::uint64_t>(header, "index_pos", error);
  out.connection_count = Number<std::uint32_t>(header, "conn_count", error);
  out.chunk_count = Number<std::uint32_t>(header, "chunk_count", error);
  if (const auto it = header.fields.find("encryptor");
      it != header.fields.end() && !it->second.empty() && it->second != "rosbag/NoEncryptor") {
    throw InputError(path, "is encrypted (" + Excerpt(it->second) + "): decrypt it first (`rosbag decrypt`)");
  }
  if (out.index_pos == 0) {
    throw InputError(path, "is not indexed: the recording did not end cleanly (run `rosbag "
                           "reindex` on it, then ingest the reindexed bag)");
  }
  if (out.index_pos < header.end() || out.index_pos > file_size) {
    error.Fail(header.pos, "the index position " + std::to_string(out.index_pos) +
                               " lies outside the file (the file is truncated?)");
  }
  return out;
}

// The chunks and their index records, up to the index, by position.
std::map<std::uint64_t, Chunk> ReadChunks(const ReadAt& read, const BagHeader& header, const LayoutError& error) {
  std::map<std::uint64_t, Chunk> chunks;
  Chunk* current = nullptr;
  for (std::uint64_t pos = header.end; pos < header.index_pos;) {
    const Record r = ParseRecord(read, header.index_pos, pos, error);
    const std::uint8_t op = Op(r, error);
    if (op == kOpChunk) {
      Chunk& c = chunks[pos];
      c.record = r;
      c.compression = Field(r, "compression", error);
      c.size = Number<std::uint32_t>(r, "size", error);
      current = &c;
    } else if (op == kOpIndexData) {
      if (current == nullptr) error.Fail(pos, "an index record precedes every chunk");
      if (Number<std::uint32_t>(r, "ver", error) != 1) error.Fail(pos, "an index record of unknown version");
      Number<std::uint32_t>(r, "conn", error);
      const auto count = Number<std::uint32_t>(r, "count", error);
      if (static_cast<std::uint64_t>(count) * 12 != r.data_len) {
        error.Fail(pos, "an index record of " + std::to_string(count) + " entries holds " +
                            std::to_string(r.data_len) + " bytes");
      }
      current->indexes.push_back(r);
    } else {
      error.Fail(pos, "unexpected record (op " + std::to_string(op) + ") between chunks");
    }
    pos = r.end();
  }
  return chunks;
}

// The index's connection records from *pos on; their ids.
std::set<std::uint32_t> ReadConnections(const ReadAt& read, std::uint64_t file_size, std::uint32_t count,
                                        std::uint64_t* pos, const LayoutError& error) {
  std::set<std::uint32_t> connections;
  for (std::uint32_t i = 0; i < count; ++i) {
    const Record r = ParseRecord(read, file_size, *pos, error);
    if (Op(r, error) != kOpConnection) error.Fail(*pos, "the index lacks a connection record");
    connections.insert(Number<std::uint32_t>(r, "conn", error));
    Field(r, "topic", error);
    std::string connection_header(r.data_len, '\0');
    read(r.data_pos, r.data_len, connection_header.data());
    ParseFields(connection_header, error, *pos);
    *pos = r.end();
  }
  return connections;
}

// One chunk-info record at *pos: the chunk it points at, and how many of
// the index records after the chunk rosbag reads (as many as the record
// names connections).
std::pair<const Chunk*, std::size_t> ReadChunkInfo(const ReadAt& read, std::uint64_t file_size,
                                                   const std::map<std::uint64_t, Chunk>& chunks,
                                                   const std::set<std::uint32_t>& connections, std::uint64_t* pos,
                                                   const LayoutError& error) {
  const Record r = ParseRecord(read, file_size, *pos, error);
  if (Op(r, error) != kOpChunkInfo) error.Fail(*pos, "the index lacks a chunk-info record");
  if (Number<std::uint32_t>(r, "ver", error) != 1) error.Fail(*pos, "a chunk-info record of unknown version");
  const auto chunk_pos = Number<std::uint64_t>(r, "chunk_pos", error);
  Number<std::uint64_t>(r, "start_time", error);
  Number<std::uint64_t>(r, "end_time", error);
  const auto count = Number<std::uint32_t>(r, "count", error);
  if (static_cast<std::uint64_t>(count) * 8 != r.data_len) {
    error.Fail(*pos, "a chunk-info record of " + std::to_string(count) + " connections holds " +
                         std::to_string(r.data_len) + " bytes");
  }
  const auto chunk = chunks.find(chunk_pos);
  if (chunk == chunks.end()) error.Fail(*pos, "a chunk-info record points at no chunk");
  std::string entries(r.data_len, '\0');
  read(r.data_pos, r.data_len, entries.data());
  std::set<std::uint32_t> distinct;
  for (std::uint32_t k = 0; k < count; ++k) {
    const std::uint32_t connection = U32(entries.data() + 8 * k);
    if (!connections.count(connection)) {
      error.Fail(*pos, "a chunk-info record names connection " + std::to_string(connection) +
                           ", which the index does not list");
    }
    distinct.insert(connection);
  }
  if (distinct.size() > chunk->second.indexes.size()) {
    error.Fail(chunk_pos, "a chunk is followed by " + std::to_string(chunk->second.indexes.size()) +
                              " index records, its chunk-info record names " + std::to_string(distinct.size()) +
                              " connections");
  }
  *pos = r.end();
  return {&chunk->second, distinct.size()};
}

// The entries of the first `index_records` index records of a chunk.
std::vector<IndexEntry> IndexEntries(const ReadAt& read, const Chunk& chunk, std::size_t index_records,
                                     const std::set<std::uint32_t>& connections, const LayoutError& error) {
  std::vector<IndexEntry> entries;
  for (std::size_t k = 0; k < index_records; ++k) {
    const Record& r = chunk.indexes[k];
    const auto connection = Number<std::uint32_t>(r, "conn", error);
    if (!connections.count(connection)) {
      error.Fail(r.pos, "an index record names connection " + std::to_string(connection) +
                            ", which the index does not list");
    }
    std::string data(r.data_len, '\0');
    read(r.data_pos, r.data_len, data.data());
    for (std::size_t e = 0; e + 12 <= data.size(); e += 12) {
      if (U32(data.data() + e + 4) > 999999999u) {
        error.Fail(r.pos, "an index entry's time has more than 10^9 nanoseconds");
      }
      entries.push_back({connection, U32(data.data() + e + 8)});
    }
  }
  return entries;
}

}  // namespace

void CheckBagLayout(const std::string& path, const BagLayoutLimits& limits) {
  const File file(path);
  const LayoutError error(path, "");
  const ReadAt read = [&file](std::uint64_t pos, std::size_t n, char* out) {
    file.Read(pos, n, out);
  };
  CheckVersionLine(file, path);
  const BagHeader header = ReadFileHeader(read, file.size(), error);
  const std::map<std::uint64_t, Chunk> chunks = ReadChunks(read, header, error);
  // The index: connection records, then chunk-info records.
  std::uint64_t pos = header.index_pos;
  const std::set<std::uint32_t> connections =
      ReadConnections(read, file.size(), header.connection_count, &pos, error);
  std::vector<std::pair<const Chunk*, std::size_t>> chunk_infos;  // chunk, index records read
  for (std::uint32_t i = 0; i < header.chunk_count; ++i) {
    chunk_infos.push_back(ReadChunkInfo(read, file.size(), chunks, connections, &pos, error));
  }
  // Inside every chunk the index points into.
  std::set<const Chunk*> checked;
  for (const auto& [chunk, index_records] : chunk_infos) {
    if (!checked.insert(chunk).second) continue;
    const std::vector<IndexEntry> entries = IndexEntries(read, *chunk, index_records, connections, error);
    if (entries.empty()) continue;
    CheckChunkRecords(ChunkBytes(file, *chunk, limits, path), *chunk, entries, connections, path);
  }
}

}  // namespace demoplan::ingest
