// The stream demoplan-read-hdf5 writes and its parent decodes
// (hdf5_isolation.h), the child's command line, and the names both sides
// know.

#include <charconv>
#include <cstring>
#include <stdexcept>

#include "common/error.h"
#include "stages/ingest/hdf5_isolation.h"
#include "stages/ingest/ingest.h"

namespace demoplan {

// robomimic's name first; then the names other converters use.
const std::vector<std::string> kHdf5AutoKeys = {"robot0_joint_pos", "joint_pos",
                                                "joint_positions", "qpos", "joint_states"};
const std::vector<std::string> kRobomimicLevels = {"worse", "okay", "better"};

namespace {

constexpr char kMagic[4] = {'D', 'P', 'H', '5'};
constexpr char kEnd[4] = {'E', 'N', 'D', '.'};
constexpr std::uint8_t kContents = 0, kError = 1;
// No name, place or message the reader writes is longer (paths included).
constexpr std::uint32_t kMaxString = 1 << 16;

class Writer {
 public:
  template <class T>
  void Put(T value) {
    out_.append(reinterpret_cast<const char*>(&value), sizeof value);
  }
  void PutString(const std::string& s) {
    const std::string cut = s.size() > kMaxString ? s.substr(0, kMaxString) : s;
    Put<std::uint32_t>(static_cast<std::uint32_t>(cut.size()));
    out_ += cut;
  }
  void PutBytes(const void* data, std::size_t size) {
    out_.append(static_cast<const char*>(data), size);
  }
  std::string Take() { return std::move(out_); }

 private:
  std::string out_;
};

// Every read checks what is left first; a short stream throws.
class Reader {
 public:
  Reader(std::string_view bytes, const std::string& path) : bytes_(bytes), path_(path) {}
  template <class T>
  T Get(const char* what) {
    T value;
    std::memcpy(&value, Take(sizeof value, what), sizeof value);
    return value;
  }
  std::string GetString(const char* what) {
    const auto size = Get<std::uint32_t>(what);
    if (size > kMaxString) Fail(std::string(what) + " longer than the stream allows");
    return std::string(Take(size, what), size);
  }
  // `count` items of `item_bytes` each must fit in what is left: a count is
  // checked before anything is allocated for it.
  void CheckCount(std::uint64_t count, std::uint64_t item_bytes, const char* what) {
    if (item_bytes != 0 && count > (bytes_.size() - at_) / item_bytes) {
      Fail(std::string(what) + " count " + std::to_string(count) + " exceeds the stream");
    }
  }
  const char* Take(std::size_t size, const char* what) {
    if (size > bytes_.size() - at_) Fail(std::string("truncated in ") + what);
    const char* p = bytes_.data() + at_;
    at_ += size;
    return p;
  }
  bool AtEnd() const { return at_ == bytes_.size(); }
  [[noreturn]] void Fail(const std::string& problem) const {
    throw InputError(path_, "the HDF5 reader (demoplan-read-hdf5) returned a malformed result (" +
                                problem + ", at byte " + std::to_string(at_) +
                                "); reading this file went wrong, it is likely malformed");
  }

 private:
  std::string_view bytes_;
  std::size_t at_ = 0;
  const std::string& path_;
};

void PutHeader(Writer& w, std::uint8_t kind) {
  w.PutBytes(kMagic, sizeof kMagic);
  w.Put<std::uint32_t>(kHdf5StreamVersion);
  w.Put<std::uint8_t>(kind);
}

}  // namespace

std::string EncodeHdf5Contents(const Hdf5Contents& contents) {
  Writer w;
  PutHeader(w, kContents);
  w.Put<std::uint32_t>(static_cast<std::uint32_t>(contents.demos.size()));
  for (int demo : contents.demos) w.Put<std::int32_t>(demo);
  w.Put<std::uint32_t>(static_cast<std::uint32_t>(contents.operators.size()));
  for (const auto& [demo, op] : contents.operators) {
    w.Put<std::int32_t>(demo);
    w.PutString(op.name);
    w.PutString(op.level);
  }
  w.Put<std::int32_t>(contents.columns);
  w.Put<std::uint32_t>(static_cast<std::uint32_t>(contents.logs.size()));
  for (const SessionLog& log : contents.logs) {
    w.PutString(log.where);
    const auto rows = static_cast<std::uint64_t>(log.values.rows());
    const auto cols = static_cast<std::uint64_t>(log.values.cols());
    w.Put<std::uint64_t>(rows);
    w.Put<std::uint64_t>(cols);
    w.PutBytes(log.time_s.data(), rows * sizeof(double));
    for (std::uint64_t r = 0; r < rows; ++r) {
      for (std::uint64_t c = 0; c < cols; ++c) w.Put<double>(log.values(r, c));
    }
  }
  w.PutBytes(kEnd, sizeof kEnd);
  return w.Take();
}

std::string EncodeHdf5Error(const std::string& where, const std::string& problem) {
  Writer w;
  PutHeader(w, kError);
  w.PutString(where);
  w.PutString(problem);
  w.PutBytes(kEnd, sizeof kEnd);
  return w.Take();
}

namespace {

// The magic and version; returns the reply's kind.
std::uint8_t ReadStreamHeader(Reader& in) {
  if (std::memcmp(in.Take(sizeof kMagic, "the header"), kMagic, sizeof kMagic) != 0) {
    in.Fail("not a demoplan HDF5 stream");
  }
  if (const auto version = in.Get<std::uint32_t>("the header"); version != kHdf5StreamVersion) {
    in.Fail("stream version " + std::to_string(version) + ", expected " + std::to_string(kHdf5StreamVersion));
  }
  return in.Get<std::uint8_t>("the header");
}

// The end marker, and nothing after it.
void ReadStreamEnd(Reader& in) {
  if (std::memcmp(in.Take(sizeof kEnd, "the end marker"), kEnd, sizeof kEnd) != 0) in.Fail("no end marker");
  if (!in.AtEnd()) in.Fail("bytes after the end marker");
}

// An error reply: the reader's InputError, raised here. The place is the
// file or a place inside it ("FILE:data/demo_0/obs/q:3:2").
[[noreturn]] void RaiseReadError(Reader& in, const std::string& path) {
  const std::string where = in.GetString("the error's place");
  const std::string problem = in.GetString("the error's message");
  ReadStreamEnd(in);
  if (where.rfind(path, 0) != 0) in.Fail("an error about another file");
  throw InputError(where, problem);
}

// The file's demo indices, ascending, at least one.
std::vector<int> ReadDemos(Reader& in) {
  std::vector<int> demos;
  const auto count = in.Get<std::uint32_t>("the demo count");
  in.CheckCount(count, sizeof(std::int32_t), "demo");
  for (std::uint32_t i = 0; i < count; ++i) {
    const auto demo = in.Get<std::int32_t>("the demo list");
    if (demo < 0 || (!demos.empty() && demo <= demos.back())) in.Fail("demo indices not ascending");
    demos.push_back(demo);
  }
  if (demos.empty()) in.Fail("no demos");
  return demos;
}

// Each demo's operator, at most one.
std::map<int, Hdf5Operator> ReadOperators(Reader& in) {
  std::map<int, Hdf5Operator> operators;
  const auto count = in.Get<std::uint32_t>("the operator count");
  in.CheckCount(count, sizeof(std::int32_t) + 2 * sizeof(std::uint32_t), "operator");
  for (std::uint32_t i = 0; i < count; ++i) {
    const auto demo = in.Get<std::int32_t>("an operator");
    Hdf5Operator op;
    op.name = in.GetString("an operator's name");
    op.level = in.GetString("an operator's level");
    if (!operators.emplace(demo, std::move(op)).second) in.Fail("a demo with two operators");
  }
  return operators;
}

// One log of the file, within the ingest limits: its place, times and
// values (row-major in the stream).
SessionLog ReadLog(Reader& in, const std::string& path, const IngestOptions& options) {
  SessionLog log;
  log.where = in.GetString("a log's place");
  if (log.where.rfind(path, 0) != 0) in.Fail("a log of another file");
  const auto rows = in.Get<std::uint64_t>("a log's shape");
  const auto cols = in.Get<std::uint64_t>("a log's shape");
  if (rows > static_cast<std::uint64_t>(options.max_samples) ||
      cols > static_cast<std::uint64_t>(options.max_channels) || (cols == 0 && rows != 0)) {
    in.Fail("a log of " + std::to_string(rows) + " x " + std::to_string(cols) + " values, beyond the ingest limits");
  }
  in.CheckCount(rows, (cols + 1) * sizeof(double), "a log's sample");
  log.time_s.resize(static_cast<long>(rows));
  std::memcpy(log.time_s.data(), in.Take(rows * sizeof(double), "a log's times"), rows * sizeof(double));
  log.values.resize(static_cast<long>(rows), static_cast<long>(cols));
  const char* values = in.Take(rows * cols * sizeof(double), "a log's values");
  for (std::uint64_t r = 0; r < rows; ++r) {
    for (std::uint64_t c = 0; c < cols; ++c) {
      std::memcpy(&log.values(r, c), values + (r * cols + c) * sizeof(double), sizeof(double));
    }
  }
  return log;
}

}  // namespace

Hdf5Contents DecodeHdf5Stream(std::string_view bytes, const std::string& path,
                              const Hdf5Request& request, const IngestOptions& options) {
  Reader in(bytes, path);
  const std::uint8_t kind = ReadStreamHeader(in);
  if (kind == kError) RaiseReadError(in, path);
  if (kind != kContents) in.Fail("unknown reply kind " + std::to_string(kind));
  Hdf5Contents out;
  out.demos = ReadDemos(in);
  out.operators = ReadOperators(in);
  out.columns = in.Get<std::int32_t>("the column count");
  if (request.columns != (out.columns >= 0) || out.columns > options.max_channels) {
    in.Fail("a column count of " + std::to_string(out.columns));
  }
  const auto logs = in.Get<std::uint32_t>("the log count");
  const std::size_t wanted = request.all_logs ? out.demos.size() : request.logs.size();
  if (logs != wanted) in.Fail(std::to_string(logs) + " logs, " + std::to_string(wanted) + " asked for");
  for (std::uint32_t i = 0; i < logs; ++i) out.logs.push_back(ReadLog(in, path, options));
  ReadStreamEnd(in);
  return out;
}

// --- the command line -------------------------------------------------------

namespace {

std::string JoinDemos(const std::vector<int>& demos) {
  std::string out;
  for (int d : demos) out += (out.empty() ? "" : ",") + std::to_string(d);
  return out;
}

// The shortest text that reads back as the same double.
std::string Exact(double v) {
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, end);
}

long ParseLong(const std::string& s) {
  std::size_t used = 0;
  const long v = std::stol(s, &used);
  if (used != s.size()) throw std::invalid_argument("not a number: " + s);
  return v;
}

}  // namespace

std::vector<std::string> Hdf5ReaderArguments(const Hdf5ReaderCall& call) {
  std::vector<std::string> args = {
      "--stream-version", std::to_string(kHdf5StreamVersion),
      "--memory-mb",      std::to_string(call.memory_mb),
      "--cpu-s",          std::to_string(call.cpu_s),
      "--key",            call.key,
      "--time-key",       call.time_key,
      "--rate-hz",        Exact(call.rate_hz),
      "--max-samples",    std::to_string(call.max_samples),
      "--max-channels",   std::to_string(call.max_channels)};
  if (call.request.operators) args.push_back("--operators");
  if (call.request.columns) args.push_back("--columns");
  if (call.request.all_logs) {
    args.insert(args.end(), {"--logs", "all"});
  } else if (!call.request.logs.empty()) {
    args.insert(args.end(), {"--logs", JoinDemos(call.request.logs)});
  }
  args.insert(args.end(), {"--", call.path});
  return args;
}

Hdf5ReaderCall ParseHdf5ReaderArguments(const std::vector<std::string>& arguments) {
  Hdf5ReaderCall call;
  bool have_path = false;
  for (std::size_t i = 0; i < arguments.size(); ++i) {
    const std::string& a = arguments[i];
    if (a == "--operators") {
      call.request.operators = true;
      continue;
    }
    if (a == "--columns") {
      call.request.columns = true;
      continue;
    }
    if (i + 1 >= arguments.size()) throw std::invalid_argument("missing value after " + a);
    const std::string& v = arguments[++i];
    if (a == "--") {
      call.path = v;
      have_path = i + 1 == arguments.size();
    } else if (a == "--stream-version") {
      if (ParseLong(v) != kHdf5StreamVersion) throw std::invalid_argument("stream version " + v);
    } else if (a == "--memory-mb") {
      call.memory_mb = ParseLong(v);
    } else if (a == "--cpu-s") {
      call.cpu_s = ParseLong(v);
    } else if (a == "--key") {
      call.key = v;
    } else if (a == "--time-key") {
      call.time_key = v;
    } else if (a == "--rate-hz") {
      std::size_t used = 0;
      call.rate_hz = std::stod(v, &used);
      if (used != v.size()) throw std::invalid_argument("not a number: " + v);
    } else if (a == "--max-samples") {
      call.max_samples = ParseLong(v);
    } else if (a == "--max-channels") {
      call.max_channels = ParseLong(v);
    } else if (a == "--logs") {
      if (v == "all") {
        call.request.all_logs = true;
        continue;
      }
      for (std::size_t at = 0; at <= v.size();) {
        const std::size_t comma = std::min(v.find(',', at), v.size());
        call.request.logs.push_back(static_cast<int>(ParseLong(v.substr(at, comma - at))));
        at = comma + 1;
      }
    } else {
      throw std::invalid_argument("unknown argument " + a);
    }
  }
  if (!have_path) throw std::invalid_argument("no file named (-- PATH last)");
  return call;
}

}  // namespace demoplan
