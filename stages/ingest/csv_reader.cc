// CSV session logs as spreadsheets and loggers write them: the delimiter
// the header uses (',', ';' or tab), RFC 4180 quoting, an optional UTF-8
// byte-order mark, '#' comment lines and blank lines.

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <deque>
#include <set>
#include <string_view>

#include "common/error.h"
#include "common/file_io.h"
#include "common/format.h"
#include "stages/ingest/ingest.h"
#include "stages/ingest/input_file.h"

namespace demoplan {
namespace {


// Splits a CSV text into records of fields. Unquoted fields are views into
// the text, without the blanks around them; a quoted field is its content
// with "" read as ", kept in `unescaped_` when it had to change.
class CsvRecords {
 public:
  CsvRecords(std::string_view text, std::string path) : text_(text), path_(std::move(path)) {}

  void set_delimiter(char d) { delimiter_ = d; }
  char delimiter() const { return delimiter_; }

  // The next record that is not blank or a comment; false at the end.
  // `row` is the file line the record starts on.
  bool Next(std::vector<std::string_view>* fields, long* row) {
    fields->clear();
    unescaped_.clear();
    while (at_ < text_.size()) {
      // Blank and comment lines.
      std::size_t p = at_;
      while (p < text_.size() && IsBlank(text_[p])) ++p;
      if (p == text_.size() || text_[p] == '\n' || text_[p] == '#') {
        const std::size_t nl = text_.find('\n', p);
        at_ = nl == std::string_view::npos ? text_.size() : nl + 1;
        ++line_;
        continue;
      }
      *row = line_;
      ReadRecord(fields);
      return true;
    }
    return false;
  }

  // The delimiter of a header line: whichever of ',', ';' and tab occurs
  // most often outside quotes (',' on a tie or when none does).
  static char DetectDelimiter(std::string_view text) {
    std::size_t counts[3] = {0, 0, 0};
    bool quoted = false;
    for (char c : text) {
      if (c == '"') quoted = !quoted;
      if (quoted) continue;
      if (c == '\n') break;
      if (c == ',') ++counts[0];
      if (c == ';') ++counts[1];
      if (c == '\t') ++counts[2];
    }
    const char delimiters[3] = {',', ';', '\t'};
    int best = 0;
    for (int i = 1; i < 3; ++i) {
      if (counts[i] > counts[best]) best = i;
    }
    return delimiters[best];
  }

 private:
  bool IsBlank(char c) const { return c == ' ' || c == '\r' || (c == '\t' && delimiter_ != '\t'); }

  void ReadRecord(std::vector<std::string_view>* fields) {
    const long record_row = line_;
    std::size_t p = at_;
    const std::size_t n = text_.size();
    while (true) {
      while (p < n && IsBlank(text_[p])) ++p;
      if (p < n && text_[p] == '"') {
        p = ReadQuoted(p, record_row, fields);
        while (p < n && IsBlank(text_[p])) ++p;
        if (p < n && text_[p] != delimiter_ && text_[p] != '\n') {
          throw InputError(Place(path_, line_, fields->size()),
                           "text after a quoted field's closing quote: '" +
                               Excerpt(text_.substr(p, text_.find('\n', p) - p)) +
                               "' (inside quotes, write \" as \"\")");
        }
      } else {
        const std::size_t start = p;
        while (p < n && text_[p] != delimiter_ && text_[p] != '\n') ++p;
        std::size_t end = p;
        while (end > start && IsBlank(text_[end - 1])) --end;
        fields->push_back(text_.substr(start, end - start));
      }
      if (p >= n) {
        at_ = n;
        return;
      }
      if (text_[p] == '\n') {
        at_ = p + 1;
        ++line_;
        return;
      }
      ++p;  // the delimiter
    }
  }

  // A quoted field from the opening quote at `p`; returns the offset after
  // the closing quote. Quoted fields may span lines.
  std::size_t ReadQuoted(std::size_t p, long record_row, std::vector<std::string_view>* fields) {
    const std::size_t start = p + 1;
    std::size_t q = start;
    bool escaped = false;
    while (true) {
      const std::size_t close = text_.find('"', q);
      if (close == std::string_view::npos) {
        throw InputError(Place(path_, record_row, fields->size() + 1),
                         "a quoted field is not closed (no matching '\"' before the end of the file)");
      }
      line_ += std::count(text_.begin() + q, text_.begin() + close, '\n');
      if (close + 1 < text_.size() && text_[close + 1] == '"') {
        escaped = true;
        q = close + 2;
        continue;
      }
      std::string_view content = text_.substr(start, close - start);
      if (escaped) {
        std::string& s = unescaped_.emplace_back();
        for (std::size_t i = 0; i < content.size(); ++i) {
          s += content[i];
          if (content[i] == '"') ++i;  // "" is one quote
        }
        content = s;
      }
      fields->push_back(content);
      return close + 1;
    }
  }

  std::string_view text_;
  std::string path_;
  char delimiter_ = ',';
  std::size_t at_ = 0;
  long line_ = 1;
  std::deque<std::string> unescaped_;
};

std::string HexByte(unsigned char c) {
  char hex[3];
  std::snprintf(hex, sizeof hex, "%02X", c);
  return hex;
}

// A number as a spreadsheet in a comma-decimal locale writes it: "0,25".
bool LooksLikeCommaDecimal(std::string_view f) {
  const std::size_t comma = f.find(',');
  if (comma == std::string_view::npos || f.find(',', comma + 1) != std::string_view::npos) {
    return false;
  }
  std::size_t i = (f[0] == '-' || f[0] == '+') ? 1 : 0;
  bool digits_before = false, digits_after = false;
  for (; i < f.size(); ++i) {
    if (i == comma) continue;
    if (f[i] < '0' || f[i] > '9') return false;
    (i < comma ? digits_before : digits_after) = true;
  }
  return digits_before && digits_after;
}

// The file's text after the checks every CSV reader makes: not empty, not
// HDF5 or UTF-16, no binary bytes; without a UTF-8 byte-order mark.
std::string_view CheckedText(const std::string& path, const std::string& bytes) {
  if (bytes.empty()) throw InputError(path, "empty file, expected a CSV header and samples");
  if (bytes.compare(0, 8, std::string("\x89HDF\r\n\x1a\n", 8)) == 0) {
    throw InputError(path, "not a text file: it is HDF5 (name it .h5 or .hdf5)");
  }
  if (bytes.rfind("#ROSBAG V", 0) == 0) {
    throw InputError(path, "not a text file: it is a ROS bag (name it .bag)");
  }
  if (bytes.size() >= 2 && ((bytes[0] == '\xFF' && bytes[1] == '\xFE') ||
                            (bytes[0] == '\xFE' && bytes[1] == '\xFF'))) {
    throw InputError(path, "UTF-16 text: save the file as UTF-8 (or plain CSV)");
  }
  std::string_view text = bytes;
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.remove_prefix(3);
  if (const std::size_t at = ingest::FirstBinaryByte(text); at != std::string::npos) {
    const std::size_t offset = at + (bytes.size() - text.size());
    const long row = 1 + std::count(bytes.begin(), bytes.begin() + offset, '\n');
    throw InputError(Place(path, row), "not a text file (binary byte 0x" +
                                           HexByte(static_cast<unsigned char>(bytes[offset])) +
                                           " at offset " + std::to_string(offset) + ")");
  }
  return text;
}

// The delimiter of the header, the first line that is neither blank nor a
// comment.
char HeaderDelimiter(std::string_view text) {
  for (std::size_t start = 0; start < text.size();) {
    const std::size_t nl = text.find('\n', start);
    const std::string_view line = Trim(text.substr(start, nl - start));
    if (!line.empty() && line[0] != '#') return CsvRecords::DetectDelimiter(text.substr(start));
    if (nl == std::string_view::npos) break;
    start = nl + 1;
  }
  return ',';
}

// Reads and checks the header; returns false when the text holds none.
bool ReadHeader(CsvRecords& records, const std::string& path, const IngestOptions& options,
                std::vector<std::string>* channels, bool* trailing_delimiter) {
  std::vector<std::string_view> fields;
  long row = 0;
  if (!records.Next(&fields, &row)) return false;
  // A delimiter after the last name, as some loggers write on every row.
  *trailing_delimiter = fields.size() > 2 && fields.back().empty();
  if (*trailing_delimiter) fields.pop_back();
  std::string first(fields[0]);
  std::transform(first.begin(), first.end(), first.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (first != "time" && first != "time_s" && first != "t") {
    throw InputError(Place(path, row, 1),
                     "the header's first column must be 'time' (seconds), got '" +
                         Excerpt(fields[0]) + "'");
  }
  if (fields.size() < 2) {
    throw InputError(Place(path, row), "the header names no channel after 'time'");
  }
  if (fields.size() - 1 > static_cast<std::size_t>(options.max_channels)) {
    throw InputError(Place(path, row), "the header names " +
                                           WithThousands(static_cast<long long>(fields.size() - 1)) +
                                           " channels, more than ingest.max_channels = " +
                                           WithThousands(options.max_channels));
  }
  std::set<std::string_view> seen;
  for (std::size_t c = 1; c < fields.size(); ++c) {
    if (fields[c].empty()) throw InputError(Place(path, row, c + 1), "empty channel name");
    if (!seen.insert(fields[c]).second) {
      throw InputError(Place(path, row, c + 1),
                       "channel '" + Excerpt(fields[c]) + "' appears twice");
    }
    channels->emplace_back(fields[c]);
  }
  return true;
}

[[noreturn]] void RefuseValue(const std::string& path, long row, std::size_t column,
                              std::string_view f, std::errc ec, char delimiter) {
  const std::string place = Place(path, row, column);
  if (f.empty()) throw InputError(place, "empty value, expected a number");
  if (ec == std::errc::result_out_of_range) {
    throw InputError(place, "value '" + Excerpt(f) + "' is out of range");
  }
  if (LooksLikeCommaDecimal(f)) {
    throw InputError(place, "'" + Excerpt(f) +
                                "' has a comma as its decimal separator; demoplan reads numbers "
                                "with a '.' (" + (delimiter == ',' ? "quoted " : "") +
                                "values such as 0,25 come from a spreadsheet in a comma-decimal "
                                "locale: export with '.' as the decimal separator)");
  }
  throw InputError(place, "'" + Excerpt(f) + "' is not a number");
}

}  // namespace

std::vector<std::string> CsvChannels(const std::string& path, const IngestOptions& options) {
  const std::string bytes = ingest::ReadWholeFile(path, options, "session file");
  const std::string_view text = CheckedText(path, bytes);
  CsvRecords records(text, path);
  records.set_delimiter(HeaderDelimiter(text));
  std::vector<std::string> channels;
  bool trailing_delimiter = false;
  if (!ReadHeader(records, path, options, &channels, &trailing_delimiter)) {
    throw InputError(path, "no header row: the file holds only blank lines or comments");
  }
  return channels;
}

SessionLog ReadCsvSession(const std::string& path, const IngestOptions& options) {
  const std::string bytes = ingest::ReadWholeFile(path, options, "session file");
  const std::string_view text = CheckedText(path, bytes);
  CsvRecords records(text, path);
  records.set_delimiter(HeaderDelimiter(text));
  SessionLog log;
  log.where = path;
  bool trailing_delimiter = false;
  if (!ReadHeader(records, path, options, &log.channels, &trailing_delimiter)) {
    throw InputError(path, "no header row: the file holds only blank lines or comments");
  }
  const std::size_t columns = log.channels.size() + 1;
  std::vector<double> values, times;
  std::vector<std::string_view> fields;
  fields.reserve(columns + 1);
  long row = 0;
  long samples = 0;
  double previous_time = 0;
  while (records.Next(&fields, &row)) {
    if (samples >= options.max_samples) {
      throw InputError(Place(path, row), "the session holds more than ingest.max_samples = " +
                                             WithThousands(options.max_samples) + " samples");
    }
    if (trailing_delimiter && fields.size() == columns + 1 && fields.back().empty()) {
      fields.pop_back();
    }
    if (fields.size() != columns) {
      throw InputError(Place(path, row, std::min(fields.size(), columns) + 1),
                       "row has " + std::to_string(fields.size()) + " columns, the header " +
                           std::to_string(columns));
    }
    for (std::size_t c = 0; c < columns; ++c) {
      std::string_view f = fields[c];
      // from_chars reads no leading '+'; spreadsheets write one.
      const std::string_view digits = !f.empty() && f[0] == '+' ? f.substr(1) : f;
      double v = 0;
      const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
      if (digits.empty() || ec != std::errc() || end != digits.data() + digits.size() ||
          (digits.size() < f.size() && (digits[0] == '-' || digits[0] == '+'))) {
        RefuseValue(path, row, c + 1, f, ec, records.delimiter());
      }
      if (!std::isfinite(v)) {
        throw InputError(Place(path, row, c + 1),
                         std::string(std::isnan(v) ? "NaN" : "infinite value") + " in column '" +
                             (c == 0 ? "time" : log.channels[c - 1]) + "'");
      }
      if (c == 0) {
        if (samples > 0 && v == previous_time) {
          throw InputError(Place(path, row, 1), "duplicate time stamp " + Excerpt(f) +
                                                    " (the previous row has the same)");
        }
        if (samples > 0 && v < previous_time) {
          throw InputError(Place(path, row, 1), "time stamps go backwards: " + Excerpt(f) +
                                                    " after " + Significant(previous_time));
        }
        previous_time = v;
        times.push_back(v);
        log.rows.push_back(row);
      } else {
        values.push_back(v);
      }
    }
    ++samples;
  }
  log.time_s = Eigen::Map<Eigen::VectorXd>(times.data(), times.size());
  log.values = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      values.data(), samples, columns - 1);
  return log;
}

}  // namespace demoplan
