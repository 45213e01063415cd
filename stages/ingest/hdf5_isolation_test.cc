// Reading session HDF5 files in a child process (hdf5_isolation.h): what
// the child returns equals what the reader returns in this process, on a
// family of h5py-written files; and every way the child can go wrong (a
// crash, a hang, a garbled or truncated reply, a missing executable, an
// interrupt) is an error naming the file, with the child gone.

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/interrupt.h"
#include "common/reporter.h"
#include "stages/ingest/hdf5_isolation.h"
#include "stages/ingest/ingest.h"
#include "stages/ingest/ingest_test_support.h"

namespace demoplan {
namespace {

using testing::Dataset;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Property;
using ::testing::StrEq;
using ::testing::Throws;
using ::testing::ThrowsMessage;

// An InputError at `where` whose message matches `message`.
template <class Matcher>
auto InputErrorAt(const std::string& where, const Matcher& message) {
  return Throws<InputError>(
      AllOf(Property(&InputError::where, where),
            Property(&std::exception::what, ::testing::MatcherCast<std::string>(message))));
}

// Writes a robomimic-layout file: arguments path seed demos rows cols
// time(0/1) masks(none/fixed/vlen) storage(contiguous/chunked/gzip) key.
// Rows vary per demo around `rows`; values are a random walk with a spread
// drawn per file.
const char* kWriteFamily = R"(
import sys
import h5py, numpy as np
path, seed, demos, rows, cols, timed, masks, storage, key = sys.argv[1:]
seed, demos, rows, cols = int(seed), int(demos), int(rows), int(cols)
rng = np.random.default_rng(seed)
spread = 10.0 ** rng.uniform(-4, 1)
order = rng.permutation(demos) * 3 + 1  # demo indices neither dense nor in order
with h5py.File(path, 'w') as f:
    for d in order:
        n = max(1, rows + int(rng.integers(-rows // 2, rows // 2 + 1)))
        q = np.cumsum(rng.normal(0, spread, (n, cols)), axis=0) + rng.normal(0, 1, cols)
        kw = {}
        if storage == 'chunked':
            kw = dict(chunks=(min(n, 7), cols))
        if storage == 'gzip':
            kw = dict(chunks=(min(n, 16), cols), compression='gzip')
        data = q[:, 0] if cols == 1 and seed % 2 else q
        f.create_dataset('data/demo_%d/obs/%s' % (d, key), data=data, **kw)
        f.create_dataset('data/demo_%d/obs/other' % d, data=rng.normal(0, 1, (n, 2)))
        if timed == '1':
            t = np.cumsum(rng.uniform(0.01, 0.2, n))
            f.create_dataset('data/demo_%d/obs/t' % d, data=t)
    if masks != 'none':
        names = ['demo_%d' % d for d in order]
        half = len(names) // 2
        for op, part in (('okay_operator_1', names[:half]), ('better_operator_2', names[half:])):
            if masks == 'vlen':
                f.create_dataset('mask/' + op, data=np.array(part, dtype=h5py.string_dtype()))
            else:
                f.create_dataset('mask/' + op, data=np.array([p.encode() for p in part], dtype='S'))
        f.create_dataset('mask/train', data=np.array([n.encode() for n in names], dtype='S'))
)";

// h5py's own reading of every demo's observation, in ascending demo order:
// one line per sample, "demo v1 v2 ..." with each double as repr writes it.
const char* kDumpFamily = R"(
import sys
import h5py, numpy as np
path, key, out = sys.argv[1:]
with h5py.File(path, 'r') as f, open(out, 'w') as o:
    for d in sorted(int(k[5:]) for k in f['data']):
        q = np.atleast_2d(f['data/demo_%d/obs/%s' % (d, key)][()].T).T
        for row in q:
            o.write('%d %s\n' % (d, ' '.join(repr(float(v)) for v in row)))
)";

struct Member {
  int seed, demos, rows, cols;
  bool timed;
  std::string masks, storage, key;
};

void ExpectSame(const Hdf5Contents& isolated, const Hdf5Contents& in_process) {
  EXPECT_EQ(isolated.demos, in_process.demos);
  EXPECT_EQ(isolated.columns, in_process.columns);
  ASSERT_EQ(isolated.operators.size(), in_process.operators.size());
  for (const auto& [demo, op] : in_process.operators) {
    ASSERT_TRUE(isolated.operators.count(demo)) << "demo " << demo;
    EXPECT_EQ(isolated.operators.at(demo).name, op.name);
    EXPECT_EQ(isolated.operators.at(demo).level, op.level);
  }
  ASSERT_EQ(isolated.logs.size(), in_process.logs.size());
  for (std::size_t i = 0; i < in_process.logs.size(); ++i) {
    const SessionLog& a = isolated.logs[i];
    const SessionLog& b = in_process.logs[i];
    EXPECT_EQ(a.where, b.where);
    ASSERT_EQ(a.values.rows(), b.values.rows());
    ASSERT_EQ(a.values.cols(), b.values.cols());
    // Bit for bit: the stream carries the doubles themselves.
    EXPECT_TRUE(a.values == b.values) << a.where;
    EXPECT_TRUE(a.time_s == b.time_s) << a.where;
    EXPECT_TRUE(a.channels.empty());
  }
}

class Hdf5Isolation : public ::testing::Test {
 protected:
  void TearDown() override {
    ::unsetenv("DEMOPLAN_READ_HDF5");
    SetInterruptRequested(false);
  }
  std::string WriteFile(const Member& m, const std::string& name) {
    const std::string script = d_.Write("write.py", kWriteFamily);
    const std::string path = d_.Path(name);
    const std::string args = "'" + path + "' " + std::to_string(m.seed) + " " +
                             std::to_string(m.demos) + " " + std::to_string(m.rows) + " " +
                             std::to_string(m.cols) + " " + (m.timed ? "1" : "0") + " " + m.masks +
                             " " + m.storage + " " + m.key;
    EXPECT_EQ(testing::RunPython(script, args), 0);
    return path;
  }
  // A stand-in for demoplan-read-hdf5: a shell script.
  void FakeReader(const std::string& body) {
    const std::string path = d_.Write("fake_reader.sh", "#!/bin/sh\n" + body + "\n");
    ::chmod(path.c_str(), 0755);
    ::setenv("DEMOPLAN_READ_HDF5", path.c_str(), 1);
  }
  // The fake reader that wrote its pid to `pid_file` is no longer running.
  static void ExpectGone(const std::string& pid_file) {
    std::ifstream in(pid_file);
    pid_t pid = 0;
    in >> pid;
    ASSERT_GT(pid, 0);
    EXPECT_NE(::kill(pid, 0), 0) << "the child is still running";
  }
  // Any small HDF5 file the fake readers are given.
  std::string SomeFile() {
    return WriteFile({1, 2, 20, 3, false, "none", "contiguous", "qpos"}, "some.h5");
  }
  Dataset d_;
};

TEST_F(Hdf5Isolation, EqualsTheInProcessReaderOnAFamilyOfFiles) {
  const std::vector<Member> family = {
      {1, 1, 20, 7, false, "none", "contiguous", "robot0_joint_pos"},
      {2, 5, 60, 7, true, "fixed", "chunked", "robot0_joint_pos"},
      {3, 12, 15, 2, false, "vlen", "gzip", "joint_pos"},
      {4, 3, 400, 12, true, "none", "gzip", "qpos"},
      {5, 8, 3, 1, false, "fixed", "contiguous", "joint_positions"},
      {6, 2, 1, 6, false, "none", "chunked", "joint_states"},
      {7, 30, 40, 3, true, "vlen", "contiguous", "robot0_joint_pos"},
      {8, 4, 1000, 1, true, "fixed", "chunked", "qpos"},
  };
  for (const Member& m : family) {
    SCOPED_TRACE("seed " + std::to_string(m.seed));
    const std::string path = WriteFile(m, "f" + std::to_string(m.seed) + ".h5");
    IngestOptions options;
    if (m.timed) options.hdf5_time_key = "t";
    if (m.seed % 3 == 0) options.hdf5_rate_hz = 7.3;
    {
      // Against h5py's reading (chunked and compressed storage included).
      const std::string dump = d_.Path("dump.txt");
      ASSERT_EQ(testing::RunPython(d_.Write("dump.py", kDumpFamily),
                                   "'" + path + "' " + m.key + " '" + dump + "'"),
                0);
      Hdf5Request all;
      all.all_logs = true;
      const Hdf5Contents read = ReadHdf5Isolated(path, all, options);
      std::ifstream in(dump);
      for (std::size_t i = 0; i < read.logs.size(); ++i) {
        const Eigen::MatrixXd& v = read.logs[i].values;
        for (long r = 0; r < v.rows(); ++r) {
          int demo = -1;
          in >> demo;
          ASSERT_EQ(demo, read.demos[i]);
          for (long c = 0; c < v.cols(); ++c) {
            std::string text;
            in >> text;
            ASSERT_EQ(std::strtod(text.c_str(), nullptr), v(r, c)) << read.logs[i].where;
          }
        }
      }
      std::string rest;
      EXPECT_FALSE(in >> rest) << "h5py read more samples";
    }
    for (int variant = 0; variant < 3; ++variant) {
      Hdf5Request request;
      request.operators = variant != 1;
      request.columns = variant != 0;
      if (variant == 0) request.all_logs = true;
      if (variant == 2) request.logs = {m.demos > 1 ? 4 : 1, 1};  // demo_4 before demo_1
      ExpectSame(ReadHdf5Isolated(path, request, options),
                 ReadHdf5InProcess(path, request, options));
    }
  }
}

TEST_F(Hdf5Isolation, TheChildsInputErrorsAreTheReadersOwn) {
  const std::string path = SomeFile();
  IngestOptions options;
  options.hdf5_key = "nope";
  Hdf5Request request;
  request.all_logs = true;
  // The in-process message is kept to compare the child's with.
  std::string in_process;
  try {
    ReadHdf5InProcess(path, request, options);
  } catch (const InputError& e) {
    in_process = e.what();
  }
  EXPECT_CONTAINS(in_process, "missing HDF5 key 'nope'");
  EXPECT_THAT([&] { ReadHdf5Isolated(path, request, options); }, ThrowsMessage<InputError>(StrEq(in_process)));
  // Over a limit: the same.
  options = IngestOptions();
  options.max_samples = 5;
  EXPECT_THROW(ReadHdf5Isolated(path, request, options), InputError);
}

TEST_F(Hdf5Isolation, ReadsSideBySideOnEveryThread) {
  std::vector<std::string> paths;
  for (int seed = 11; seed < 17; ++seed) {
    paths.push_back(WriteFile({seed, 4, 50, 5, false, "fixed", "chunked", "qpos"},
                              "p" + std::to_string(seed) + ".h5"));
  }
  Hdf5Request request;
  request.operators = true;
  request.all_logs = true;
  const IngestOptions options;
  std::vector<Hdf5Contents> isolated(paths.size() * 4);
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < isolated.size(); ++i) {
    threads.emplace_back(
        [&, i] { isolated[i] = ReadHdf5Isolated(paths[i % paths.size()], request, options); });
  }
  for (auto& t : threads) t.join();
  for (std::size_t i = 0; i < isolated.size(); ++i) {
    ExpectSame(isolated[i], ReadHdf5InProcess(paths[i % paths.size()], request, options));
  }
}

TEST_F(Hdf5Isolation, AHangingChildIsKilledAtTheTimeout) {
  const std::string path = SomeFile();
  const std::string pid_file = d_.Path("pid");
  FakeReader("echo $$ > '" + pid_file + "'; exec sleep 60");
  IngestOptions options;
  options.hdf5_read_s = 0.5;
  const auto start = std::chrono::steady_clock::now();
  EXPECT_THAT([&] { ReadHdf5Isolated(path, Hdf5Request{}, options); },
              InputErrorAt(path, AllOf(HasSubstr("did not finish reading this file within 0.5 s"),
                                       HasSubstr("ingest.hdf5_read_s"))));
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GE(took, 0.5);
  EXPECT_LT(took, 5.0);
  ExpectGone(pid_file);
}

TEST_F(Hdf5Isolation, ACrashIsAnInputErrorNamingTheSignal) {
  const std::string path = SomeFile();
  FakeReader("kill -SEGV $$");
  EXPECT_THAT([&] { ReadHdf5Isolated(path, Hdf5Request{}, IngestOptions()); },
              ThrowsMessage<InputError>(StrEq(path + ": libhdf5 crashed reading this file (signal 11, SIGSEGV); the "
                                                     "file is malformed")));
  FakeReader("kill -ABRT $$");
  EXPECT_THROW(ReadHdf5Isolated(path, Hdf5Request{}, IngestOptions()), InputError);
}

TEST_F(Hdf5Isolation, ATruncatedOrGarbledReplyIsAnErrorNamingTheFile) {
  const std::string path = SomeFile();
  Hdf5Request request;
  request.operators = true;
  request.all_logs = true;
  const IngestOptions options;
  const std::string good = EncodeHdf5Contents(ReadHdf5InProcess(path, request, options));
  // Every truncation of a good reply, decoded directly: refused, naming the file.
  for (std::size_t size = 0; size < good.size(); ++size) {
    EXPECT_THAT([&] { DecodeHdf5Stream(std::string_view(good).substr(0, size), path, request, options); },
                InputErrorAt(path, HasSubstr("returned a malformed result")))
        << "a reply cut at " << size << " bytes";
  }
  // Random bytes flipped: refused or decoded, never a crash or an unbounded
  // allocation (the sanitizer build runs this too).
  std::mt19937 rng(7);
  int refused = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    std::string bad = good;
    for (int k = 0; k < 1 + trial % 4; ++k) bad[rng() % bad.size()] = static_cast<char>(rng());
    try {
      DecodeHdf5Stream(bad, path, request, options);
    } catch (const InputError&) {
      ++refused;
    }
  }
  EXPECT_GT(refused, 0);
  // A child that writes garbage, or a reply cut short, through the pipe.
  const std::string cut = d_.Write("cut.bin", good.substr(0, good.size() / 2));
  FakeReader("cat '" + cut + "'");
  EXPECT_THAT([&] { ReadHdf5Isolated(path, request, options); },
              ThrowsMessage<InputError>(HasSubstr(path + ": the HDF5 reader (demoplan-read-hdf5) returned a "
                                                         "malformed result (truncated")));
  FakeReader("head -c 100000 /dev/urandom");
  EXPECT_THROW(ReadHdf5Isolated(path, request, options), InputError);
  // A reply for more logs than were asked for.
  Hdf5Request fewer;
  fewer.logs = {1};
  EXPECT_THROW(DecodeHdf5Stream(good, path, fewer, options), InputError);
}

TEST_F(Hdf5Isolation, AnErrorReplyIsThrownAsTheInputErrorItCarries) {
  const std::string path = SomeFile();
  const std::string reply = EncodeHdf5Error(path + ":data/demo_1/obs/qpos:3:2", "NaN");
  EXPECT_THAT([&] { DecodeHdf5Stream(reply, path, Hdf5Request{}, IngestOptions()); },
              Throws<InputError>(AllOf(Property(&InputError::where, path + ":data/demo_1/obs/qpos:3:2"),
                                       Property(&InputError::problem, "NaN"))));
  // An error about some other file is not believed.
  EXPECT_THAT([&] { DecodeHdf5Stream(EncodeHdf5Error("/etc/passwd", "x"), path, Hdf5Request{}, IngestOptions()); },
              ThrowsMessage<InputError>(HasSubstr("malformed result")));
}

TEST_F(Hdf5Isolation, AChildThatFailsOtherwiseIsNotTakenForTheFile) {
  const std::string path = SomeFile();
  FakeReader("echo 'something broke' >&2; exit 1");
  // A try block: the error must be a runtime_error that is not an
  // InputError, which a message matcher cannot tell.
  try {
    ReadHdf5Isolated(path, Hdf5Request{}, IngestOptions());
    ADD_FAILURE();
  } catch (const InputError&) {
    ADD_FAILURE() << "an internal failure reported as the file's";
  } catch (const std::runtime_error& e) {
    EXPECT_CONTAINS(e.what(), "(exit 1): something broke");
  }
}

TEST_F(Hdf5Isolation, AMissingReaderIsAClearErrorNotAFallback) {
  const std::string path = SomeFile();
  ::setenv("DEMOPLAN_READ_HDF5", d_.Path("no_such_reader").c_str(), 1);
  EXPECT_THAT([&] { ReadHdf5Isolated(path, Hdf5Request{}, IngestOptions()); },
              ThrowsMessage<InputError>(HasSubstr("no_such_reader: not an executable file (demoplan reads HDF5 "
                                                  "session files with demoplan-read-hdf5")));
}

TEST_F(Hdf5Isolation, AnInterruptKillsTheChildAndCancels) {
  const std::string path = SomeFile();
  const std::string pid_file = d_.Path("pid");
  FakeReader("echo $$ > '" + pid_file + "'; exec sleep 60");
  std::thread press([] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    SetInterruptRequested(true);
  });
  const auto start = std::chrono::steady_clock::now();
  EXPECT_THROW(ReadHdf5Isolated(path, Hdf5Request{}, IngestOptions()), Cancelled);
  press.join();
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(took, 3.0);
  ExpectGone(pid_file);
}

TEST_F(Hdf5Isolation, AFifoIsRefusedBeforeAnyChildWaitsOnIt) {
  const std::string fifo = d_.Path("s.h5");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  FakeReader("exit 9");  // never run
  EXPECT_THROW(ReadHdf5Isolated(fifo, Hdf5Request{}, IngestOptions()), InputError);
}

TEST(ReadingBudget, ReadingsSideBySideNeverHoldMoreThanTheBudget) {
  ReadingBudget budget(10);
  std::atomic<int> inside{0}, most{0}, done{0};
  std::vector<std::thread> readers;
  for (int t = 0; t < 8; ++t) {
    readers.emplace_back([&] {
      const ReadingShare share(budget, 4);
      const int now = ++inside;
      int seen = most.load();
      while (now > seen && !most.compare_exchange_weak(seen, now)) {
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      --inside;
      ++done;
    });
  }
  for (auto& r : readers) r.join();
  EXPECT_EQ(done.load(), 8);
  EXPECT_LE(most.load(), 2);  // 2 x 4 fit in 10, 3 x 4 do not
  EXPECT_GE(most.load(), 1);
  EXPECT_EQ(budget.held(), 0u);
}

TEST(ReadingBudget, AReadingLargerThanTheBudgetRunsAloneRatherThanNever) {
  ReadingBudget budget(10);
  std::atomic<bool> small_in{false};
  std::thread small;
  {
    const ReadingShare big(budget, 25);
    EXPECT_EQ(budget.held(), 25u);
    small = std::thread([&] {
      const ReadingShare share(budget, 1);
      small_in = true;
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    EXPECT_FALSE(small_in.load()) << "a reading got in beside one that fills the budget";
  }
  small.join();
  EXPECT_TRUE(small_in.load());
  EXPECT_EQ(budget.held(), 0u);
}

TEST(ReadingBudget, AnInterruptWhileWaitingCancels) {
  ReadingBudget budget(10);
  const ReadingShare held(budget, 8);
  SetInterruptRequested(true);
  EXPECT_THROW(ReadingShare(budget, 4), Cancelled);
  SetInterruptRequested(false);
  EXPECT_EQ(budget.held(), 8u);
}

TEST(ReadingBudget, ThisMachinesBudgetIsItsMemoryOrItsContainersLimit) {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  const std::size_t physical = static_cast<std::size_t>(pages) * static_cast<std::size_t>(page) >> 20;
  EXPECT_EQ(ReadingBudget::ForThisMachine().megabytes(), MachineMemoryMegabytes());
  EXPECT_LE(MachineMemoryMegabytes(), physical);
  EXPECT_GE(MachineMemoryMegabytes(), 1u);
}

TEST(Hdf5ReaderArguments, RoundTrip) {
  Hdf5ReaderCall call;
  call.path = "--odd name.h5";
  call.request.operators = true;
  call.request.logs = {3, 1, 20};
  call.key = "--key";
  call.time_key = "";
  call.rate_hz = 0.1 + 0.2;
  call.max_samples = 123;
  call.max_channels = 4;
  call.memory_mb = 99;
  call.cpu_s = 7;
  const Hdf5ReaderCall back = ParseHdf5ReaderArguments(Hdf5ReaderArguments(call));
  EXPECT_EQ(back.path, call.path);
  EXPECT_EQ(back.request.operators, true);
  EXPECT_EQ(back.request.columns, false);
  EXPECT_EQ(back.request.all_logs, false);
  EXPECT_EQ(back.request.logs, call.request.logs);
  EXPECT_EQ(back.key, call.key);
  EXPECT_EQ(back.time_key, "");
  EXPECT_EQ(back.rate_hz, call.rate_hz);
  EXPECT_EQ(back.max_samples, 123);
  EXPECT_EQ(back.max_channels, 4);
  EXPECT_EQ(back.memory_mb, 99);
  EXPECT_EQ(back.cpu_s, 7);
  EXPECT_THROW(ParseHdf5ReaderArguments({"--bogus", "1", "--", "x"}), std::invalid_argument);
  EXPECT_THROW(ParseHdf5ReaderArguments({"--memory-mb", "1"}), std::invalid_argument);
}

}  // namespace
}  // namespace demoplan
