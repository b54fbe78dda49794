// The sinks a run streams its rows into (experiments/output/output.hpp): the CSV as it is written,
// and the bounded figure data that keeps a long run's envelope.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "shakearray/experiments/output/output.hpp"
#include "temp_folder.hpp"

namespace shakearray {
namespace {

namespace fs = std::filesystem;

class Sinks : public TempFolderTest {
 protected:
  Sinks() : TempFolderTest("sinks") {}
};

std::vector<std::vector<double>> read_rows(const fs::path& p, std::string* header) {
  std::ifstream in(p);
  std::getline(in, *header);
  std::vector<std::vector<double>> rows;
  for (std::string line; std::getline(in, line);) {
    std::stringstream ss(line);
    std::vector<double> row;
    for (std::string cell; std::getline(ss, cell, ',');) row.push_back(std::stod(cell));
    rows.push_back(row);
  }
  return rows;
}

// Rows handed over in uneven blocks come out as every 3rd row, in order, to 8 digits.
TEST_F(Sinks, CsvHistoryWritesEveryDecimatedRowAsTheBlocksCome) {
  const std::vector<std::string> channels{"a", "b"};
  std::vector<double> rows;
  for (int k = 0; k < 1000; ++k) rows.insert(rows.end(), {std::sin(0.01 * k), 1e5 * k});
  CsvHistorySink sink(dir_ / "h.csv", 3);
  sink.begin(channels, 100.0, 1, 1000);
  for (std::size_t start : {0u, 1u, 512u, 700u}) {
    const std::size_t end = start == 700u ? 1000u : (start == 0u ? 1u : (start == 1u ? 512u : 700u));
    sink.write(rows.data() + 2 * start, end - start);
  }
  sink.end();
  std::string header;
  const auto out = read_rows(dir_ / "h.csv", &header);
  EXPECT_EQ(header, "t_s,a,b");
  ASSERT_EQ(out.size(), 334u);  // rows 0, 3, ..., 999
  for (std::size_t i = 0; i < out.size(); ++i) {
    const std::size_t k = 3 * i;
    EXPECT_NEAR(out[i][0], static_cast<double>(k) / 100.0, 1e-9);
    EXPECT_NEAR(out[i][1], rows[2 * k], 1e-7);
    EXPECT_NEAR(out[i][2], rows[2 * k + 1], 1e-7 * std::abs(rows[2 * k + 1]));
  }
}

// A run 50 times longer than the figure's budget: at most the budget of rows, and the
// envelope keeps the run's extremes, including a one-sample spike.
TEST_F(Sinks, FigureDataKeepsALongRunsEnvelopeInBoundedRows) {
  const std::vector<std::string> channels{"x", "y"};
  const std::size_t n = 50 * 2000;
  std::vector<double> rows;
  for (std::size_t k = 0; k < n; ++k) rows.insert(rows.end(), {std::sin(0.003 * static_cast<double>(k)), 0.0});
  rows[2 * 33333 + 1] = 7.5;  // a spike on y
  FigureDataSink sink(dir_ / "f.csv", {"y", "x"}, 2000);
  sink.begin(channels, 1000.0, 1, n);
  sink.write(rows.data(), n);
  sink.end();
  std::string header;
  const auto out = read_rows(dir_ / "f.csv", &header);
  EXPECT_EQ(header, "t_s,y,x");
  EXPECT_LE(out.size(), 2000u);
  EXPECT_GE(out.size(), 1900u);
  double ymax = 0.0, xmin = 0.0, xmax = 0.0, tlast = -1.0;
  for (const auto& r : out) {
    EXPECT_GE(r[0], tlast);  // time never goes back
    tlast = r[0];
    ymax = std::max(ymax, r[1]);
    xmin = std::min(xmin, r[2]);
    xmax = std::max(xmax, r[2]);
  }
  EXPECT_EQ(ymax, 7.5);
  EXPECT_NEAR(xmin, -1.0, 1e-5);
  EXPECT_NEAR(xmax, 1.0, 1e-5);
  EXPECT_NEAR(tlast, static_cast<double>(n - 1) / 1000.0, 1e-9);
}

// A short run is passed through as it is.
TEST_F(Sinks, FigureDataOfAShortRunIsEveryRow) {
  const std::vector<double> rows{1.0, 2.0, 3.0};
  FigureDataSink sink(dir_ / "f.csv", {"x"}, 2000);
  sink.begin({"x"}, 10.0, 1, 3);
  sink.write(rows.data(), 3);
  sink.end();
  std::string header;
  const auto out = read_rows(dir_ / "f.csv", &header);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[2][1], 3.0);
  EXPECT_NEAR(out[2][0], 0.2, 1e-12);
}

}  // namespace
}  // namespace shakearray
