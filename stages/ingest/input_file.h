#ifndef DEMOPLAN_STAGES_INGEST_INPUT_FILE_H_
#define DEMOPLAN_STAGES_INGEST_INPUT_FILE_H_

// What the ingest readers share: how a file is read within the ingest
// limits, which format a session file is, and number formatting for
// messages. Internal to stages/ingest.

#include <cstdint>
#include <string>
#include <string_view>

namespace demoplan {

struct IngestOptions;

namespace ingest {

// The offset of the first byte a text file does not hold (NUL and control
// characters other than tab, newline, carriage return and form feed), or
// npos.
std::size_t FirstBinaryByte(std::string_view bytes);

// ingest.max_file_mb in bytes, and its name for messages.
std::uint64_t MaxFileBytes(const IngestOptions& options);
std::string MaxFileLimitName(const IngestOptions& options);

// The whole file, refused when larger than ingest.max_file_mb (checked
// before anything is allocated).
std::string ReadWholeFile(const std::string& path, const IngestOptions& options,
                          const std::string& what);

// Throws InputError unless `path` is a regular file no larger than
// ingest.max_file_mb; returns its size.
std::uint64_t CheckSessionFileSize(const std::string& path, const IngestOptions& options);

enum class LogFormat { kCsv, kHdf5, kBag, kUnknown };

// By the file name's extension (.csv .tsv .txt, .h5 .hdf5 .hdf, .bag), and
// for other names by the file's first bytes.
LogFormat FormatOf(const std::string& path);
// Whether a file name's extension is one of a session log.
bool HasSessionExtension(const std::string& path);
const char* FormatName(LogFormat format);

}  // namespace ingest
}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_INGEST_INPUT_FILE_H_
