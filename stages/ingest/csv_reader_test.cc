// CSV dialects: every dialect of one table reads as the plain comma form
// does, and as the numbers that were written.

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "stages/ingest/ingest.h"
#include "stages/ingest/ingest_test_support.h"

namespace demoplan {
namespace {

using testing::Dataset;

struct Table {
  std::vector<std::string> channels;
  std::vector<std::vector<double>> rows;  // time, then one value per channel
};

Table RandomTable(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> channels(1, 9), rows(2, 60);
  std::normal_distribution<double> value(0.0, 3.0);
  std::uniform_real_distribution<double> step(1e-4, 0.5);
  Table t;
  const int c = channels(rng);
  for (int k = 0; k < c; ++k) t.channels.push_back("j" + std::to_string(k + 1));
  double time = value(rng);
  for (int r = rows(rng); r > 0; --r) {
    std::vector<double> row = {time};
    for (int k = 0; k < c; ++k) row.push_back(value(rng));
    t.rows.push_back(row);
    time += step(rng);
  }
  return t;
}

struct Dialect {
  std::string delimiter = ",";
  bool quote_header = false, quote_values = false, bom = false, crlf = false;
};

std::string Shortest(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

std::string Write(const Table& t, const Dialect& d) {
  const std::string eol = d.crlf ? "\r\n" : "\n";
  std::string out = d.bom ? "\xEF\xBB\xBF" : "";
  const auto quoted = [](const std::string& s, bool q) { return q ? "\"" + s + "\"" : s; };
  out += quoted("time", d.quote_header);
  for (const auto& c : t.channels) out += d.delimiter + quoted(c, d.quote_header);
  out += eol;
  for (const auto& row : t.rows) {
    for (std::size_t k = 0; k < row.size(); ++k) {
      out += (k ? d.delimiter : "") + quoted(Shortest(row[k]), d.quote_values);
    }
    out += eol;
  }
  return out;
}

// ReadCsvSession's InputError ("" when it reads the file).
std::string CsvError(const std::string& path) {
  try {
    ReadCsvSession(path, IngestOptions{});
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CsvReader, EveryDialectReadsAsTheNumbersWritten) {
  const std::vector<Dialect> dialects = {
      {},
      {";", true, false, false, false},
      {"\t", false, false, true, false},
      {",", true, true, true, true},
      {";", true, true, false, true},
      {"\t", true, false, false, true},
  };
  Dataset d;
  for (unsigned seed = 1; seed <= 25; ++seed) {
    const Table t = RandomTable(seed);
    for (std::size_t i = 0; i < dialects.size(); ++i) {
      SCOPED_TRACE("seed " + std::to_string(seed) + ", dialect " + std::to_string(i));
      const std::string path = d.Write("s.csv", Write(t, dialects[i]));
      const SessionLog log = ReadCsvSession(path, IngestOptions{});
      ASSERT_EQ(log.channels, t.channels);
      ASSERT_EQ(log.values.rows(), static_cast<long>(t.rows.size()));
      for (std::size_t r = 0; r < t.rows.size(); ++r) {
        ASSERT_EQ(log.time_s[r], t.rows[r][0]);
        for (std::size_t k = 0; k < t.channels.size(); ++k) {
          ASSERT_EQ(log.values(r, k), t.rows[r][k + 1]);
        }
        // Rows count file lines; the header is row 1.
        ASSERT_EQ(log.rows[r], static_cast<long>(r) + 2);
      }
    }
  }
}

TEST(CsvReader, QuotedFieldsFollowRfc4180) {
  Dataset d;
  // A delimiter and a doubled quote inside quotes belong to the name.
  const std::string path =
      d.Write("s.csv", "\"time\",\"elbow, left\",\"say \"\"hi\"\"\"\n0,1,2\n1,\"3\",4\n");
  const SessionLog log = ReadCsvSession(path, IngestOptions{});
  EXPECT_EQ(log.channels, (std::vector<std::string>{"elbow, left", "say \"hi\""}));
  EXPECT_EQ(log.values(1, 0), 3.0);
  // A quoted name may span lines; rows after it keep their file line.
  const std::string multi = d.Write("m.csv", "time,\"a\nb\",c\n0,1,2\n1,3,4\n2,x,1\n");
  EXPECT_CONTAINS(CsvError(multi), multi + ":5:2: 'x' is not a number");
}

TEST(CsvReaderRefuses, AnUnclosedQuoteOrTextAfterIt) {
  Dataset d;
  const std::string open = d.Write("s.csv", "time,a\n0,\"1\n1,2\n");
  EXPECT_CONTAINS(CsvError(open), open + ":2:2: a quoted field is not closed");
  const std::string after = d.Write("t.csv", "time,a\n0,\"1\"x\n");
  EXPECT_CONTAINS(CsvError(after), after + ":2:2: text after a quoted field's closing quote");
}

TEST(CsvReaderRefuses, ACommaDecimalSeparatorSayingSo) {
  Dataset d;
  const std::string semicolon = d.Write("s.csv", "time;a\n0;1\n0,5;2,25\n");
  EXPECT_CONTAINS(CsvError(semicolon), semicolon + ":3:1: '0,5' has a comma as its decimal separator");
  const std::string quoted = d.Write("q.csv", "time,a\n0,1\n1,\"2,25\"\n");
  EXPECT_CONTAINS(CsvError(quoted), quoted + ":3:2: '2,25' has a comma as its decimal separator");
}

TEST(CsvReaderRefuses, Utf16AndBadValuesWithTheirPlace) {
  Dataset d;
  const std::string utf16 = d.Write("u.csv", std::string("\xFF\xFEt\0i\0", 6));
  EXPECT_CONTAINS(CsvError(utf16), utf16 + ": UTF-16 text");
  // The byte-order mark is not part of the first name, and the places of
  // a tab-separated file are those of its lines and fields.
  const std::string tabs = d.Write("t.csv", "\xEF\xBB\xBFtime\ta\tb\n0\t1\t2\n1\t3\n");
  EXPECT_CONTAINS(CsvError(tabs), tabs + ":3:3: row has 2 columns, the header 3");
}

TEST(Ingest, QuotedSemicolonSessionsIngestAsCommaOnes) {
  Dataset d;
  d.Manifest("  - {file: s1.csv, demonstrator: alice}\n  - {file: s2.csv, demonstrator: bob}\n");
  Table two;
  two.channels = {"a", "b"};
  for (int r = 0; r < 20; ++r) two.rows.push_back({0.01 * r, std::sin(0.3 * r), -1.5 + 0.1 * r});
  d.Write("s1.csv", Write(two, {}));
  d.Write("s2.csv", Write(two, {";", true, true, true, true}));
  const Trajectories out = IngestDataset(d.dir(), {}, SilentReporter());
  ASSERT_EQ(out.sessions.size(), 2u);
  EXPECT_EQ(out.sessions[0].q, out.sessions[1].q);
  EXPECT_EQ(out.sessions[0].time_s, out.sessions[1].time_s);
}

}  // namespace
}  // namespace demoplan
