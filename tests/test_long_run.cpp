// Long runs: the time history handed over every second with a progress file saying where
// the data ends; a 30-minute run at 4096 Hz on two tables in memory that does not grow with
// it and without a NaN; a run killed by SIGKILL keeps its data up to the last second.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <thread>

#include "cli_fixture.hpp"
#include "shakearray/experiments/output/output.hpp"

namespace shakearray {
namespace {

// The data rows in the first `bytes` bytes of a CSV (the header not counted); each row must
// end in a newline.
std::size_t rows_in(const std::string& text, std::size_t bytes) {
  EXPECT_LE(bytes, text.size());
  EXPECT_TRUE(bytes == 0 || text[bytes - 1] == '\n');
  std::size_t n = 0;
  for (std::size_t i = 0; i < std::min(bytes, text.size()); ++i) n += text[i] == '\n';
  return n == 0 ? 0 : n - 1;
}

TEST_F(Cli, TheHistoryIsHandedOverEverySecondWithWhereTheDataEnds) {
  const double fs = 4096.0;
  const std::vector<std::string> channels{"a", "b"};
  CsvHistorySink sink(dir_ / "h.csv", 4, dir_ / "progress.json");
  const std::size_t total = 40 * 4096, block = 512;
  sink.begin(channels, fs, 1, total);
  std::vector<double> rows(2 * block);
  std::size_t produced = 0;
  for (std::size_t start = 0; start < total; start += block) {
    for (std::size_t k = 0; k < block; ++k) {
      rows[2 * k] = std::sin(0.001 * static_cast<double>(start + k));
      rows[2 * k + 1] = static_cast<double>(start + k);
    }
    sink.write(rows.data(), block);
    produced += block;
    // What is on disk now, read as another process would, says where it ends; and what is
    // not yet handed over, with the producer's block held back, is less than a second.
    const auto p = nlohmann::json::parse(slurp(dir_ / "progress.json"));
    EXPECT_FALSE(p["complete"].get<bool>());
    const std::string text = slurp(dir_ / "h.csv");
    const auto bytes = p["bytes"].get<std::size_t>(), n = p["rows"].get<std::size_t>();
    ASSERT_EQ(rows_in(text, bytes), n);
    const auto samples = p["samples"].get<std::size_t>();
    EXPECT_EQ(n, (samples + 3) / 4);
    EXPECT_LT(produced + (block - 1) - samples, 4096u) << produced;
    if (n > 0) {
      EXPECT_DOUBLE_EQ(p["t_end_s"].get<double>(), static_cast<double>(4 * (n - 1)) / fs);
    }
  }
  sink.end();
  const auto p = nlohmann::json::parse(slurp(dir_ / "progress.json"));
  EXPECT_TRUE(p["complete"].get<bool>());
  EXPECT_EQ(p["bytes"].get<std::size_t>(), fs::file_size(dir_ / "h.csv"));
  EXPECT_EQ(p["rows"].get<std::size_t>(), total / 4);
}

// A record of `minutes` minutes at 100 Hz: a 1.3 Hz sine under a half-sine envelope [g].
fs::path write_record(const fs::path& p, double minutes) {
  std::ofstream f(p);
  const int n = static_cast<int>(minutes * 60.0 * 100.0);
  for (int k = 0; k < n; ++k) {
    const double t = 0.01 * k;
    f << t << " " << 0.03 * std::sin(2.0 * std::numbers::pi * 1.3 * t) * std::sin(std::numbers::pi * t / (n * 0.01))
      << "\n";
  }
  return p;
}

std::vector<std::string> long_run_args(const fs::path& record, const fs::path& out, int decimation) {
  return {"simulate", "--no-plots",
          "--out",    out.string(),
          "--set",    "simulate.record=\"" + record.string() + "\"",
          "--set",    "simulate.record_unit=g",
          "--set",    "simulate.amplitude_scale=1",
          "--set",    "simulate.log_decimation=" + std::to_string(decimation),
          "--set",    "compensator.name=ffc"};
}

TEST_F(Cli, AThirtyMinuteRunAt4096HzOnTwoTablesInFlatMemoryWithoutANaN) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "peak RSS is not meaningful under AddressSanitizer";
#else
  auto peak_kb = [&](const fs::path& record, const std::string& out) {
    const RunResult r = run(long_run_args(record, dir_ / out, 256));
    EXPECT_EQ(r.rc, 0) << r.err;
    struct rusage u {};
    getrusage(RUSAGE_CHILDREN, &u);  // the largest of the children so far
    return static_cast<long>(u.ru_maxrss);
  };
  const long one = peak_kb(write_record(dir_ / "one.txt", 1.0), "one");
  const long thirty = peak_kb(write_record(dir_ / "thirty.txt", 30.0), "thirty");
  std::printf("peak RSS: %ld kB for 1 minute, %ld kB for 30 minutes\n", one, thirty);
  // What grows is the record itself, held at its own 100 Hz (about 56 bytes a sample, 10 MB
  // for 30 minutes); the 7.4 million ticks' log would take 1.06 GB.
  EXPECT_LT(thirty - one, 16 * 1024);
  const auto m = nlohmann::json::parse(slurp(dir_ / "thirty" / "metrics.json"));
  EXPECT_EQ(m["status"], "ok");
  EXPECT_TRUE(m["events"].empty());
  const auto samples = m["samples"].get<std::size_t>();
  EXPECT_EQ(samples, m["reference"]["samples"].get<std::size_t>());
  EXPECT_GT(samples, 1800u * 4096u);
  for (const auto& t : m["tables"]) {
    for (const char* k : {"nrms_error_percent_J2", "normalized_peak_error_percent_J3", "time_delay_ms_J1"})
      EXPECT_TRUE(std::isfinite(t["acceleration"][k].get<double>())) << k;
    EXPECT_TRUE(std::isfinite(t["fas_error_percent"].get<double>()));
  }
  // Every logged value finite, and the progress file says the file is whole.
  std::ifstream csv(dir_ / "thirty" / "time_history.csv");
  std::string line;
  std::getline(csv, line);
  std::size_t rows = 0;
  while (std::getline(csv, line)) {
    std::stringstream ss(line);
    std::string field;
    while (std::getline(ss, field, ',')) ASSERT_TRUE(std::isfinite(std::stod(field))) << rows << ": " << line;
    ++rows;
  }
  EXPECT_EQ(rows, (samples + 255) / 256);
  const auto p = nlohmann::json::parse(slurp(dir_ / "thirty" / "progress.json"));
  EXPECT_TRUE(p["complete"].get<bool>());
  EXPECT_EQ(p["rows"].get<std::size_t>(), rows);
#endif
}

TEST_F(Cli, AKilledSimulationKeepsItsDataUpToTheLastSecond) {
  const fs::path record = write_record(dir_ / "ten.txt", 10.0), out = dir_ / "k";
  const std::vector<std::string> args = long_run_args(record, out, 16);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::vector<char*> argv{const_cast<char*>(SHAKEARRAY_BIN)};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    freopen("/dev/null", "w", stderr);
    freopen("/dev/null", "w", stdout);
    execv(SHAKEARRAY_BIN, argv.data());
    _exit(127);
  }
  const fs::path staging = dir_ / ("k.partial-" + std::to_string(pid));
  // Kill it once 60 s of the 10 minutes are on disk.
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120)) {
    try {
      const auto p = nlohmann::json::parse(slurp(staging / "progress.json"));
      if (p["samples"].get<std::size_t>() > 60 * 4096) break;
    } catch (const std::exception&) {
      // not there yet
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  ASSERT_TRUE(fs::exists(staging / "progress.json"));
  const auto p = nlohmann::json::parse(slurp(staging / "progress.json"));
  EXPECT_FALSE(p["complete"].get<bool>());
  const std::string killed = slurp(staging / "time_history.csv");
  const auto bytes = p["bytes"].get<std::size_t>();
  EXPECT_EQ(rows_in(killed, bytes), p["rows"].get<std::size_t>());
  EXPECT_FALSE(fs::exists(out));
  // The next run to the same folder keeps the killed run's data, renamed, and says so.
  const RunResult r = run(args);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.err.find("was killed while writing"), std::string::npos) << r.err;
  const fs::path kept = dir_ / ("k.interrupted-" + std::to_string(pid));
  ASSERT_TRUE(fs::exists(kept / "time_history.csv"));
  EXPECT_EQ(slurp(kept / "time_history.csv"), killed);
  // The killed run's data, up to where its progress file says, is the complete run's.
  const std::string whole = slurp(out / "time_history.csv");
  ASSERT_GT(whole.size(), bytes);
  EXPECT_EQ(whole.compare(0, bytes, killed, 0, bytes), 0);
}

}  // namespace
}  // namespace shakearray
