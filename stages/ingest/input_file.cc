#include "stages/ingest/input_file.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/error.h"
#include "common/file_io.h"
#include "stages/ingest/ingest.h"

namespace demoplan::ingest {

namespace fs = std::filesystem;

std::size_t FirstBinaryByte(std::string_view bytes) {
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(bytes[i]);
    if (c < 0x20 && c != '\t' && c != '\n' && c != '\r' && c != '\f') return i;
  }
  return std::string::npos;
}

std::uint64_t MaxFileBytes(const IngestOptions& options) {
  return static_cast<std::uint64_t>(options.max_file_mb) << 20;
}

std::string MaxFileLimitName(const IngestOptions& options) {
  return "ingest.max_file_mb = " + std::to_string(options.max_file_mb);
}

std::string ReadWholeFile(const std::string& path, const IngestOptions& options,
                          const std::string& what) {
  return ReadBoundedFile(path, MaxFileBytes(options), MaxFileLimitName(options), what);
}

std::uint64_t CheckSessionFileSize(const std::string& path, const IngestOptions& options) {
  RequireRegularFile(path, "session file");
  const std::uint64_t size = fs::file_size(path);
  if (size > MaxFileBytes(options)) {
    throw InputError(path, "holds " + ByteSize(size) + ", more than " + MaxFileLimitName(options) +
                               " (" + ByteSize(MaxFileBytes(options)) + ")");
  }
  return size;
}

namespace {

std::string LowerExtension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

}  // namespace

LogFormat FormatOf(const std::string& path) {
  const std::string ext = LowerExtension(path);
  if (ext == ".csv" || ext == ".tsv" || ext == ".txt") return LogFormat::kCsv;
  if (ext == ".h5" || ext == ".hdf5" || ext == ".hdf") return LogFormat::kHdf5;
  if (ext == ".bag") return LogFormat::kBag;
  std::ifstream in(path, std::ios::binary);
  char head[13] = {};
  in.read(head, sizeof head);
  const std::string start(head, static_cast<std::size_t>(in.gcount()));
  if (start.rfind(std::string("\x89HDF\r\n\x1a\n", 8), 0) == 0) return LogFormat::kHdf5;
  if (start.rfind("#ROSBAG V", 0) == 0) return LogFormat::kBag;
  return LogFormat::kCsv;
}

bool HasSessionExtension(const std::string& path) {
  const std::string ext = LowerExtension(path);
  for (const char* e : {".csv", ".tsv", ".h5", ".hdf5", ".hdf", ".bag"}) {
    if (ext == e) return true;
  }
  return false;
}

const char* FormatName(LogFormat format) {
  switch (format) {
    case LogFormat::kCsv: return "CSV";
    case LogFormat::kHdf5: return "HDF5";
    case LogFormat::kBag: return "ROS bag";
    case LogFormat::kUnknown: break;
  }
  return "unknown";
}

}  // namespace demoplan::ingest
