// MATLAB v7.3 files (experiments/output/mat_file.hpp), read back through libmatio: every
// kind of variable holds what was written, bit for bit.
#include <gtest/gtest.h>
#include <matio.h>

#include <complex>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <sstream>

#include "cli_fixture.hpp"
#include "mat_read.hpp"
#include "shakearray/experiments/output/mat_file.hpp"
#include "shakearray/experiments/suite/suite.hpp"
#include "temp_folder.hpp"

namespace shakearray {
namespace {

class MatFileTest : public TempFolderTest {
 protected:
  MatFileTest() : TempFolderTest("mat") {}
};

using testing::text_of;

TEST_F(MatFileTest, EveryKindOfVariableReadsBackAsWritten) {
  const auto path = dir_ / "x.mat";
  {
    MatFile f(path);
    f.matrix("m", 2, 3, std::vector<double>{1, 2, 3, 4, 5, 6.125});
    f.complex_matrix("h", 2, 1, std::vector<std::complex<double>>{{1, -2}, {0.5, 3}});
    f.texts("channels", {"t_s", "table1.acceleration_m_s2"});
    f.text("name", "default");
    f.json("metrics", nlohmann::json::parse(R"({"a": 1.5, "tables": [{"j2": 29.7, "name": "t1"}, {"name": "t22", "note": "x"}],
                                                 "v": [1, 2], "ok": true, "table1.x": "s", "2nd": null,
                                                 "m": [[1, 2], [3, 4], [5, 6]], "names": ["x", "±5 %"], "mixed": [1, "a"]})"));
    for (int block = 0; block < 3; ++block) {
      std::vector<double> rows;
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 3; ++c) rows.push_back(100.0 * block + 10.0 * r + c);
      f.append_rows("data", 3, rows);
    }
    f.close();
  }
  mat_t* mat = Mat_Open(path.c_str(), MAT_ACC_RDONLY);
  ASSERT_NE(mat, nullptr);
  EXPECT_EQ(Mat_GetVersion(mat), MAT_FT_MAT73);
  matvar_t* m = Mat_VarRead(mat, "m");
  ASSERT_NE(m, nullptr);
  ASSERT_EQ(m->dims[0], 2u);
  ASSERT_EQ(m->dims[1], 3u);
  EXPECT_EQ(static_cast<const double*>(m->data)[5], 6.125);
  Mat_VarFree(m);
  matvar_t* h = Mat_VarRead(mat, "h");
  ASSERT_NE(h, nullptr);
  ASSERT_TRUE(h->isComplex);
  const auto* split = static_cast<const mat_complex_split_t*>(h->data);
  EXPECT_EQ(static_cast<const double*>(split->Re)[1], 0.5);
  EXPECT_EQ(static_cast<const double*>(split->Im)[0], -2.0);
  Mat_VarFree(h);
  matvar_t* ch = Mat_VarRead(mat, "channels");
  ASSERT_NE(ch, nullptr);
  ASSERT_EQ(ch->class_type, MAT_C_CHAR);  // a char matrix, a name a row padded with spaces
  ASSERT_EQ(ch->dims[0], 2u);
  ASSERT_EQ(ch->dims[1], 24u);
  EXPECT_EQ(testing::rows_of(ch), (std::vector<std::string>{"t_s", "table1.acceleration_m_s2"}));
  Mat_VarFree(ch);
  matvar_t* name = Mat_VarRead(mat, "name");
  ASSERT_NE(name, nullptr);
  EXPECT_EQ(text_of(name), "default");
  Mat_VarFree(name);
  matvar_t* s = Mat_VarRead(mat, "metrics");
  ASSERT_NE(s, nullptr);
  ASSERT_EQ(s->class_type, MAT_C_STRUCT);
  const matvar_t* a = Mat_VarGetStructFieldByName(s, "a", 0);
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(*static_cast<const double*>(a->data), 1.5);
  const matvar_t* tables = Mat_VarGetStructFieldByName(s, "tables", 0);
  ASSERT_NE(tables, nullptr);
  // objects: a struct of columns, a missing number NaN, texts a char matrix
  ASSERT_EQ(tables->class_type, MAT_C_STRUCT);
  const matvar_t* j2 = Mat_VarGetStructFieldByName(const_cast<matvar_t*>(tables), "j2", 0);
  ASSERT_NE(j2, nullptr);
  ASSERT_EQ(j2->dims[0], 2u);
  ASSERT_EQ(j2->dims[1], 1u);
  EXPECT_EQ(static_cast<const double*>(j2->data)[0], 29.7);
  EXPECT_TRUE(std::isnan(static_cast<const double*>(j2->data)[1]));
  EXPECT_EQ(testing::rows_of(Mat_VarGetStructFieldByName(const_cast<matvar_t*>(tables), "name", 0)),
            (std::vector<std::string>{"t1", "t22"}));
  EXPECT_EQ(testing::rows_of(Mat_VarGetStructFieldByName(const_cast<matvar_t*>(tables), "note", 0)),
            (std::vector<std::string>{"", "x"}));  // a key one lacks: blank there
  // rows of numbers: a matrix, one a row
  const matvar_t* mm = Mat_VarGetStructFieldByName(s, "m", 0);
  ASSERT_NE(mm, nullptr);
  ASSERT_EQ(mm->dims[0], 3u);
  ASSERT_EQ(mm->dims[1], 2u);
  EXPECT_EQ(static_cast<const double*>(mm->data)[1], 3.0);  // (2, 1), column-major
  EXPECT_EQ(static_cast<const double*>(mm->data)[3], 2.0);  // (1, 2)
  // strings (UTF-8 in, UTF-16 stored): a char matrix
  const matvar_t* names = Mat_VarGetStructFieldByName(s, "names", 0);
  ASSERT_NE(names, nullptr);
  ASSERT_EQ(names->dims[0], 2u);
  ASSERT_EQ(names->dims[1], 4u);  // "±5 %" is 4 UTF-16 units
  ASSERT_EQ(names->data_type, MAT_T_UINT16);
  EXPECT_EQ(static_cast<const std::uint16_t*>(names->data)[1], 0x00B1u);  // (2, 1): '±'
  // anything else: a struct of item1 ... itemN
  const matvar_t* mixed = Mat_VarGetStructFieldByName(s, "mixed", 0);
  ASSERT_NE(mixed, nullptr);
  ASSERT_EQ(mixed->class_type, MAT_C_STRUCT);
  EXPECT_EQ(testing::field_number(mixed, "item1"), 1.0);
  EXPECT_EQ(text_of(Mat_VarGetStructFieldByName(const_cast<matvar_t*>(mixed), "item2", 0)), "a");
  EXPECT_NE(Mat_VarGetStructFieldByName(s, "table1_x", 0), nullptr);
  EXPECT_NE(Mat_VarGetStructFieldByName(s, "x2nd", 0), nullptr);
  Mat_VarFree(s);
  matvar_t* renamed = Mat_VarRead(mat, "renamed");
  ASSERT_NE(renamed, nullptr);
  // in the document's key order (nlohmann::json's: sorted), row k of key renamed to row k of field
  EXPECT_EQ(testing::rows_of(Mat_VarGetStructFieldByName(renamed, "key", 0)),
            (std::vector<std::string>{"2nd", "table1.x"}));
  EXPECT_EQ(testing::rows_of(Mat_VarGetStructFieldByName(renamed, "field", 0)),
            (std::vector<std::string>{"x2nd", "table1_x"}));
  Mat_VarFree(renamed);
  matvar_t* d = Mat_VarRead(mat, "data");
  ASSERT_NE(d, nullptr);
  ASSERT_EQ(d->dims[0], 12u);
  ASSERT_EQ(d->dims[1], 3u);
  const auto* dv = static_cast<const double*>(d->data);
  for (std::size_t r = 0; r < 12; ++r)
    for (std::size_t c = 0; c < 3; ++c)
      EXPECT_EQ(dv[c * 12 + r], 100.0 * static_cast<double>(r / 4) + 10.0 * static_cast<double>(r % 4) + static_cast<double>(c));
  Mat_VarFree(d);
  Mat_Close(mat);
}

TEST(MatFile, UnitsAndNamesFollowTheProjectsSuffixes) {
  EXPECT_EQ(unit_of_column("t_s"), "s");
  EXPECT_EQ(unit_of_column("table1.acceleration_m_s2"), "m/s^2");
  EXPECT_EQ(unit_of_column("table1.velocity_m_s"), "m/s");
  EXPECT_EQ(unit_of_column("table1.displacement_m"), "m");
  EXPECT_EQ(unit_of_column("table1.delta_p_pa"), "Pa");
  EXPECT_EQ(unit_of_column("table1.force_n"), "N");
  EXPECT_EQ(unit_of_column("table1.drive"), "");
  EXPECT_EQ(unit_of_column("f_hz"), "Hz");
  EXPECT_EQ(matlab_name("time_delay_ms_J1"), "time_delay_ms_J1");
  EXPECT_EQ(matlab_name("a.b-c"), "a_b_c");
  EXPECT_EQ(matlab_name("1x"), "x1x");
  EXPECT_EQ(matlab_name(std::string(80, 'a')).size(), 63u);
}

TEST_F(MatFileTest, AFileThatCannotBeCreatedIsRefusedNamingIt) {
  try {
    MatFile f(dir_ / "no" / "such" / "x.mat");
    FAIL() << "created";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no/such/x.mat"), std::string::npos) << e.what();
  }
}

// `simulate --format mat`: simulate.mat's time history is time_history.csv to its last
// printed digit (each value of the .mat, printed as the CSV prints it, is the CSV's text),
// with the CSV's column names and their units, and its metrics are metrics.json's.
TEST_F(Cli, SimulateFormatMatHoldsTheCsvToItsLastDigit) {
  const fs::path out = dir_ / "s";
  const RunResult r = run({"simulate", "--no-plots", "--format", "mat", "--set", "simulate.time_scale=0.1", "--out",
                           out.string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto [header, rows] = testing::split_csv(slurp(out / "time_history.csv"));
  ASSERT_GT(rows.size(), 100u);
  testing::MatReader mat(out / "simulate.mat");
  ASSERT_TRUE(mat.open());
  const std::vector<std::string> names = mat.texts("channels"), unit_names = mat.texts("units");
  const matvar_t* data = mat["data"];
  ASSERT_NE(data, nullptr);
  ASSERT_EQ(names, header);
  ASSERT_EQ(unit_names.size(), header.size());
  for (std::size_t c = 0; c < header.size(); ++c) EXPECT_EQ(unit_names[c], unit_of_column(header[c]));
  ASSERT_EQ(data->dims[0], rows.size());
  ASSERT_EQ(data->dims[1], header.size());
  const auto* d = static_cast<const double*>(data->data);
  std::size_t checked = 0;
  for (std::size_t k = 0; k < rows.size(); ++k)
    for (std::size_t c = 0; c < header.size(); ++c) {
      char buf[40];
      const double v = d[c * rows.size() + k];
      const auto e = c == 0 ? std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 9)
                            : std::to_chars(buf, buf + sizeof buf, v, std::chars_format::scientific, 7);
      ASSERT_EQ(std::string(buf, e.ptr), rows[k][c]) << header[c] << " row " << k;
      ++checked;
    }
  EXPECT_EQ(checked, rows.size() * header.size());
  EXPECT_EQ(unit_names[1], "m/s^2");
  matvar_t* metrics = mat["metrics"];
  ASSERT_NE(metrics, nullptr);
  const nlohmann::json m = nlohmann::json::parse(slurp(out / "metrics.json"));
  const matvar_t* tables = Mat_VarGetStructFieldByName(metrics, "tables", 0);
  ASSERT_NE(tables, nullptr);
  const matvar_t* acc = Mat_VarGetStructFieldByName(const_cast<matvar_t*>(tables), "acceleration", 0);
  ASSERT_NE(acc, nullptr);  // tables: a struct of columns, a table a row
  const std::vector<double> j2 = testing::field_values(acc, "nrms_error_percent_J2");
  ASSERT_EQ(j2.size(), m["tables"].size());
  for (std::size_t k = 0; k < j2.size(); ++k)
    EXPECT_EQ(j2[k], m["tables"][k]["acceleration"]["nrms_error_percent_J2"].get<double>());
  const RunResult xlsx = run({"simulate", "--format", "xlsx", "--out", (dir_ / "x").string()});
  EXPECT_EQ(xlsx.rc, 2);
  EXPECT_NE(xlsx.err.find("the formats are csv and mat"), std::string::npos) << xlsx.err;
  const RunResult paper = run({"paper", "--format", "mat", "--out", (dir_ / "p").string()});
  EXPECT_EQ(paper.rc, 2);
  EXPECT_NE(paper.err.find("--format mat belongs to simulate"), std::string::npos) << paper.err;
  EXPECT_FALSE(fs::exists(dir_ / "x"));
  EXPECT_FALSE(fs::exists(dir_ / "p"));
}

// `freq --format mat`: frequency_response.mat's H is the CSV's, bit for bit (the CSV is
// written shortest-round-trip), and the state space in it rebuilds H independently:
// C_a (j 2 pi f I - A)^-1 B + D_a, C_a the rows of outputs "table{i}.acceleration", at a few
// of the grid's frequencies, within 1e-9 of the response's size.
TEST_F(Cli, FreqFormatMatHoldsTheResponseAndAStateSpaceThatRebuildsIt) {
  const fs::path out = dir_ / "f";
  const RunResult r = run({"freq", "--no-plots", "--format", "mat", "--out", out.string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  const testing::SplitCsv csv = testing::split_csv(slurp(out / "frequency_response.csv"));
  ASSERT_EQ(csv.header, (std::vector<std::string>{"f_hz", "H11_re", "H11_im", "H12_re", "H12_im", "H21_re", "H21_im",
                                                  "H22_re", "H22_im"}));
  const std::vector<std::vector<double>> rows = testing::numbers(csv.rows);
  testing::MatReader mat(out / "frequency_response.mat");
  ASSERT_TRUE(mat.open());
  const std::vector<double> f = mat.values("f_hz");
  const matvar_t* H = mat["H"];
  ASSERT_NE(H, nullptr);
  ASSERT_EQ(f.size(), rows.size());
  ASSERT_EQ(H->dims[1], 4u);
  EXPECT_EQ(mat.texts("channels"), (std::vector<std::string>{"H11", "H12", "H21", "H22"}));
  const auto* split = static_cast<const mat_complex_split_t*>(H->data);
  const auto* re = static_cast<const double*>(split->Re);
  const auto* im = static_cast<const double*>(split->Im);
  const std::size_t F = rows.size();
  for (std::size_t k = 0; k < F; ++k) {
    ASSERT_EQ(f[k], rows[k][0]);
    for (std::size_t c = 0; c < 4; ++c) {
      ASSERT_EQ(re[c * F + k], rows[k][1 + 2 * c]) << k << " " << c;
      ASSERT_EQ(im[c * F + k], rows[k][2 + 2 * c]) << k << " " << c;
    }
  }
  const auto matrix = [&](const char* name) {
    const matvar_t* v = mat[name];
    EXPECT_NE(v, nullptr) << name;
    return Eigen::MatrixXd(Eigen::Map<const Eigen::MatrixXd>(static_cast<const double*>(v->data),
                                                             static_cast<Eigen::Index>(v->dims[0]),
                                                             static_cast<Eigen::Index>(v->dims[1])));
  };
  const Eigen::MatrixXd A = matrix("A"), B = matrix("B"), C = matrix("C"), D = matrix("D");
  const std::vector<std::string> output_names = mat.texts("outputs");
  ASSERT_EQ(output_names.size(), static_cast<std::size_t>(C.rows()));
  std::vector<Eigen::Index> acc;
  for (std::size_t k = 0; k < output_names.size(); ++k)
    for (int i = 1; i <= 2; ++i)
      if (output_names[k] == "table" + std::to_string(i) + ".acceleration") acc.push_back(static_cast<Eigen::Index>(k));
  ASSERT_EQ(acc.size(), 2u);
  double worst = 0.0, largest = 0.0;
  for (std::size_t k = 0; k < F; k += F / 7) {
    const std::complex<double> s(0.0, 2.0 * 3.14159265358979323846 * rows[k][0]);
    const Eigen::MatrixXcd X =
        (s * Eigen::MatrixXcd::Identity(A.rows(), A.cols()) - A.cast<std::complex<double>>()).partialPivLu().solve(
            B.cast<std::complex<double>>());
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) {
        const std::complex<double> h = (C.row(acc[static_cast<std::size_t>(i)]).cast<std::complex<double>>() * X.col(j))(0) +
                                       D(acc[static_cast<std::size_t>(i)], j);
        const std::complex<double> from_csv(rows[k][1 + 2 * (2 * i + j)], rows[k][2 + 2 * (2 * i + j)]);
        worst = std::max(worst, std::abs(h - from_csv));
        largest = std::max(largest, std::abs(from_csv));
      }
  }
  EXPECT_GT(largest, 0.5);
  EXPECT_LE(worst, 1e-9 * largest);
}

// `bench --format mat`: results.mat's struct holds results.csv's columns, a column of numbers
// as its numbers (its printed values, read back, bit for bit; empty fields NaN) and any
// other as its texts.
TEST_F(Cli, BenchFormatMatHoldsTheResultsColumns) {
  const fs::path out = dir_ / "b";
  const fs::path tiny = fs::path(SHAKEARRAY_SOURCE_DIR) / "tests" / "data" / "suite_tiny.toml";
  const RunResult r = run({"bench", "--suite", tiny.string(), "--jobs", "2", "--no-plots", "--format", "mat", "--out",
                           out.string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  const SuiteTable table = read_suite_table(slurp(out / "results.csv"));
  std::vector<std::string> j2, compensator;
  for (const auto& f : table.rows) {
    j2.push_back(f[static_cast<std::size_t>(table.column("j2_nrms_pct"))]);
    compensator.push_back(f[static_cast<std::size_t>(table.column("compensator"))]);
  }
  ASSERT_EQ(j2.size(), 24u);
  testing::MatReader mat(out / "results.mat");
  ASSERT_TRUE(mat.open());
  matvar_t* results = mat["results"];
  ASSERT_NE(results, nullptr);
  const matvar_t* mj2 = Mat_VarGetStructFieldByName(results, "j2_nrms_pct", 0);
  const matvar_t* mc = Mat_VarGetStructFieldByName(results, "compensator", 0);
  ASSERT_TRUE(mj2 && mc);
  ASSERT_EQ(mj2->dims[0], 24u);
  ASSERT_EQ(mc->class_type, MAT_C_CHAR);
  const std::vector<std::string> mcompensator = testing::rows_of(mc);
  ASSERT_EQ(mcompensator.size(), 24u);
  std::size_t nan = 0;
  for (std::size_t k = 0; k < 24; ++k) {
    const double v = static_cast<const double*>(mj2->data)[k];
    if (j2[k].empty()) {
      EXPECT_TRUE(std::isnan(v));
      ++nan;
    } else {
      EXPECT_EQ(v, std::stod(j2[k])) << k;
    }
    EXPECT_EQ(mcompensator[k], compensator[k]);
  }
  EXPECT_GT(nan, 0u);  // the unstable DOB's rows have no J2
  EXPECT_FALSE(fs::exists(out / ("results.mat.partial-" + std::to_string(::getpid()))));
}

}  // namespace
}  // namespace shakearray
