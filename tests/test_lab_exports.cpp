// Lab records as labs export them (identify/lab_data.hpp): every reader against the CSV of
// the same data, the MTS DAQ export of datasets/lab/ and its truth, clipping, offsets.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <algorithm>
#include <functional>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "shakearray/identify/identify.hpp"
#include "shakearray/identify/lab_data.hpp"
#include "shakearray/identify/synthetic.hpp"

namespace shakearray {
namespace {

namespace fs = std::filesystem;
using identify::ChannelSpec;
using identify::Detrend;
using identify::LabDataError;
using identify::LabDataSpec;
using identify::LabRecord;
using identify::Role;

constexpr std::size_t kN = 600;
constexpr double kFs = 200.0;

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6f", v);
  return b;
}

// The data every format holds: time [s], an acceleration [m/s^2], a force [kN].
struct Data {
  std::vector<std::string> t, a, f;
  Data() {
    for (std::size_t k = 0; k < kN; ++k) {
      const double s = static_cast<double>(k) / kFs;
      t.push_back(num(s));
      a.push_back(num(std::sin(2.0 * std::numbers::pi * 3.0 * s) + 0.3 * std::sin(2.0 * std::numbers::pi * 17.0 * s)));
      f.push_back(num(1.5 * std::cos(2.0 * std::numbers::pi * 5.0 * s)));
    }
  }
};

class LabExports : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / ("shakearray_exports_" +
                                             std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  // The acceleration and force channels, the units given only where the file states none.
  static LabDataSpec spec(const fs::path& file, const std::string& time, const std::string& acc = "acc",
                          const std::string& force = "force", const std::string& unit_a = "", const std::string& unit_f = "") {
    LabDataSpec s;
    s.file = file;
    s.time_column = time;
    s.channels = {ChannelSpec("a", acc, Role::kAcceleration, unit_a, 1.0, Detrend::kNone),
                  ChannelSpec("f", force, Role::kForce, unit_f, 1.0, Detrend::kNone)};
    return s;
  }
  // The CSV of the data, read: the answer every other format must give.
  LabRecord baseline() {
    std::string csv = "time,acc,force\ns,m/s2,kN\n";
    for (std::size_t k = 0; k < kN; ++k) csv += d_.t[k] + "," + d_.a[k] + "," + d_.f[k] + "\n";
    return identify::read_lab_data(spec(write("baseline.csv", csv), "time"));
  }
  static void expect_same(const LabRecord& got, const LabRecord& want) {
    EXPECT_EQ(got.samples, want.samples);
    EXPECT_NEAR(got.fs_hz, want.fs_hz, 1e-9 * want.fs_hz);
    for (const char* name : {"a", "f"}) {
      ASSERT_EQ(got.channel(name).si.size(), want.channel(name).si.size()) << name;
      for (std::size_t k = 0; k < want.samples; ++k)
        ASSERT_EQ(got.channel(name).si[k], want.channel(name).si[k]) << name << " at sample " << k + 1;
    }
  }
  Data d_;
  fs::path dir_;
};

TEST_F(LabExports, MtsDaqTextWithHeaderDateTimeAndEventsReadsAsTheCsv) {
  const LabRecord want = baseline();
  std::string t = "Header Size:  7\r\nVersion:  2\r\nSampling Interval:  0.005\r\nSampling Rate:  200\r\nSample Count:  600\r\n"
                  "Device Serial Number:  0\r\nSample Number, Date/Time, acc, force, Events\r\n";
  for (std::size_t k = 0; k < kN; ++k) {
    char stamp[64];
    const int ms = 674 + static_cast<int>(5 * k);
    std::snprintf(stamp, sizeof stamp, "03/02/2026 04:%02d:%02d.%03d PM", 5 + (36 + ms / 1000) / 60, (36 + ms / 1000) % 60,
                  ms % 1000);
    char number[16];
    std::snprintf(number, sizeof number, "%10zu", k + 1);
    t += std::string(number) + ",   " + stamp + ", " + d_.a[k] + ", " + d_.f[k] +
         (k == 0 ? ", DAQ Start" : k + 1 == kN ? ", DAQ Stop" : "") + "\r\n";
  }
  const fs::path p = write("daq.txt", t);
  // Timed by the header's interval (no time column); the sample numbers checked.
  const LabRecord r = identify::read_lab_data(spec(p, "time", "acc", "force", "m/s2", "kN"));
  expect_same(r, want);
  EXPECT_NE(r.time_source.find("Sampling Interval"), std::string::npos) << r.time_source;
  // Timed by its date-time column instead: the same rate.
  const LabRecord by_clock = identify::read_lab_data(spec(p, "Date/Time", "acc", "force", "m/s2", "kN"));
  EXPECT_NEAR(by_clock.fs_hz, kFs, 1e-6);
  EXPECT_LT(by_clock.jitter_worst, 1e-6);
  // The events column is text: not a channel.
  LabDataSpec events = spec(p, "time", "Events", "force", "m/s2", "kN");
  try {
    (void)identify::read_lab_data(events);
    ADD_FAILURE() << "an events column read as a channel";
  } catch (const LabDataError& e) {
    EXPECT_NE(std::string(e.what()).find("holds text"), std::string::npos) << e.what();
  }
  // A sample missing: the header's interval cannot time the rows.
  std::string gap = t;
  const std::size_t at = gap.find("\r\n        10,");
  gap.erase(at, gap.find("\r\n", at + 2) - at);
  try {
    (void)identify::read_lab_data(spec(write("gap.txt", gap), "time", "acc", "force", "m/s2", "kN"));
    ADD_FAILURE() << "a missing sample read";
  } catch (const LabDataError& e) {
    EXPECT_NE(std::string(e.what()).find("the header states 600 samples"), std::string::npos) << e.what();
  }
}

TEST_F(LabExports, Mts793AndTestSuiteExportsReadAsTheCsv) {
  const LabRecord want = baseline();
  std::string m793 = "MTS793|MPT|ENU|1|0|.|/|:|1|0|0|A\nData Acquisition: daq 1\nStation Name: table\n\n"
                     "Running Time\tacc\tforce\nsec\tm/s^2\tkN\n";
  for (std::size_t k = 0; k < kN; ++k) m793 += d_.t[k] + "\t" + d_.a[k] + "\t" + d_.f[k] + "\n";
  expect_same(identify::read_lab_data(spec(write("793.dat", m793), "time")), want);
  std::string ts = "\"Test Run Name\",\"run 1\"\n\"Test Date\",\"12/22/2026\"\n\"Time\",\"acc\",\"force\"\n\"s\",\"m/s^2\",\"kN\"\n";
  for (std::size_t k = 0; k < kN; ++k) ts += "\"" + d_.t[k] + "\",\"" + d_.a[k] + "\",\"" + d_.f[k] + "\"\n";
  expect_same(identify::read_lab_data(spec(write("testsuite.csv", ts), "time")), want);
}

TEST_F(LabExports, DelimitedTextWithAUnitsRowTimeInMsAndSampleNumbersReadAsTheCsv) {
  const LabRecord want = baseline();
  for (const std::string sep : {"\t", ";", " "}) {
    std::string t = "time" + sep + "acc" + sep + "force\ns" + sep + "m/s2" + sep + "kN\n";
    for (std::size_t k = 0; k < kN; ++k) t += d_.t[k] + sep + d_.a[k] + sep + d_.f[k] + "\n";
    SCOPED_TRACE("separator '" + sep + "'");
    expect_same(identify::read_lab_data(spec(write("sep.txt", t), "time")), want);
  }
  // Time in ms, with the units in the names.
  std::string ms = "Time (ms),Acc (m/s2),Force [kN]\n";
  for (std::size_t k = 0; k < kN; ++k) ms += num(5.0 * static_cast<double>(k)) + "," + d_.a[k] + "," + d_.f[k] + "\n";
  expect_same(identify::read_lab_data(spec(write("ms.csv", ms), "time", "Acc", "Force")), want);
  // A sample number timed by the header's interval.
  std::string sn = "Sample Interval = 5 ms\nSample\tacc\tforce\n\tm/s2\tkN\n";
  for (std::size_t k = 0; k < kN; ++k) sn += std::to_string(k) + "\t" + d_.a[k] + "\t" + d_.f[k] + "\n";
  const LabRecord r = identify::read_lab_data(spec(write("samples.txt", sn), "Sample"));
  expect_same(r, want);
  EXPECT_NE(r.time_source.find("Sample Interval"), std::string::npos) << r.time_source;
}

TEST_F(LabExports, LabviewLvmWithTwoSegmentsReadsAsTheCsv) {
  const LabRecord want = baseline();
  std::string t = "LabVIEW Measurement\t\nWriter_Version\t2\nReader_Version\t2\nSeparator\tTab\nDecimal_Separator\t.\n"
                  "Multi_Headings\tNo\nX_Columns\tOne\nTime_Pref\tRelative\n***End_of_Header***\t\n\n";
  for (int seg = 0; seg < 2; ++seg) {
    const std::size_t k0 = seg * kN / 2;
    t += "Channels\t2\t\nSamples\t300\t300\t\nY_Unit_Label\tm/s^2\tkN\t\nX_Dimension\tTime\tTime\t\nX0\t" + d_.t[k0] +
         "\t" + d_.t[k0] + "\t\nDelta_X\t0.005000\t0.005000\t\n***End_of_Header***\t\t\t\nX_Value\tacc\tforce\tComment\n";
    for (std::size_t k = k0; k < k0 + kN / 2; ++k) t += d_.t[k] + "\t" + d_.a[k] + "\t" + d_.f[k] + "\n";
    t += "\n";
  }
  expect_same(identify::read_lab_data(spec(write("two.lvm", t), "X_Value")), want);
  // The default time finds X_Value; a segment that restarts its time follows the last.
  std::string restart = t;
  const std::size_t second = restart.rfind("X_Value");
  std::string tail = restart.substr(second);
  for (std::size_t k = kN / 2; k < kN; ++k) {
    const std::string from = "\n" + d_.t[k] + "\t", to = "\n" + d_.t[k - kN / 2] + "\t";
    tail.replace(tail.find(from), from.size(), to);
  }
  restart = restart.substr(0, second) + tail;
  const LabRecord r = identify::read_lab_data(spec(write("restart.lvm", restart), "time"));
  expect_same(r, want);
  ASSERT_FALSE(r.notes.empty());
  EXPECT_NE(r.notes.back().find("segment 2 restarts its time"), std::string::npos) << r.notes.back();
}

TEST_F(LabExports, Hdf5DatasetsByPathReadAsTheCsv) {
  const LabRecord want = baseline();
  const fs::path p = dir_ / "rec.h5";
  {
    const hid_t file = H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    const hid_t group = H5Gcreate2(file, "/daq", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const hsize_t n = kN;
    auto put = [&](const char* path, const std::vector<std::string>& text, const char* unit) {
      std::vector<double> v;
      for (const std::string& s : text) v.push_back(std::stod(s));
      const hid_t space = H5Screate_simple(1, &n, nullptr);
      const hid_t d = H5Dcreate2(file, path, H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
      if (unit) {
        const hid_t str = H5Tcopy(H5T_C_S1);
        H5Tset_size(str, std::string(unit).size());
        const hid_t scalar = H5Screate(H5S_SCALAR);
        const hid_t a = H5Acreate2(d, "units", str, scalar, H5P_DEFAULT, H5P_DEFAULT);
        H5Awrite(a, str, unit);
        H5Aclose(a);
        H5Sclose(scalar);
        H5Tclose(str);
      }
      H5Dclose(d);
      H5Sclose(space);
    };
    put("/daq/time", d_.t, "s");
    put("/daq/acc", d_.a, "m/s^2");
    put("/daq/force", d_.f, "kN");
    H5Gclose(group);
    H5Fclose(file);
  }
  expect_same(identify::read_lab_data(spec(p, "/daq/time", "/daq/acc", "daq/force")), want);
  try {
    (void)identify::read_lab_data(spec(p, "/daq/time", "/daq/nothing", "daq/force"));
    ADD_FAILURE() << "a missing dataset read";
  } catch (const LabDataError& e) {
    EXPECT_NE(std::string(e.what()).find("no dataset '/daq/nothing'"), std::string::npos) << e.what();
  }
}

// The synthetic MTS DAQ export (datasets/lab/, its README): read as it is, and its transfer
// fit gives its truth: a gain of 1.01, a pole at 7 Hz, 4 samples of delay (3.5 ms beyond
// the zero-order hold's half sample, for the record is the command's Tustin response).
TEST(LabExportDaq, TheSyntheticMtsDaqExportGivesItsTruth) {
  LabDataSpec s;
  s.file = fs::path(SHAKEARRAY_SOURCE_DIR) / "datasets" / "lab" / "mts_daq_chirp_synthetic.txt";
  s.channels = {ChannelSpec("xc", "CHANNEL2", Role::kReference, "mm", 10.0),
                ChannelSpec("x", "CHANNEL0", Role::kDisplacement, "mm", 10.0),
                ChannelSpec("f", "CHANNEL1", Role::kForce, "N", 9806.65)};
  const LabRecord rec = identify::read_lab_data(s);
  EXPECT_EQ(rec.samples, 20000u);
  EXPECT_NEAR(rec.fs_hz, 1000.0, 1e-9);
  identify::TransferSpec t;
  t.poles = 1;
  t.common.input = "xc";
  t.common.outputs = {"x"};
  t.common.band_lo_hz = 0.5;
  t.common.band_hi_hz = 20.0;
  t.common.segment_s = 2.0;
  t.common.domain = identify::Domain::kTime;
  const identify::FitResult r = identify::fit_transfer(rec, t);
  ASSERT_TRUE(r.solve.converged);
  ASSERT_TRUE(r.transfer.has_value());
  EXPECT_NEAR(r.transfer->gain, 1.01, 0.002);
  ASSERT_EQ(r.transfer->poles.size(), 1u);
  EXPECT_NEAR(r.transfer->poles[0].frequency_hz, 7.0, 0.05);
  EXPECT_NEAR(r.transfer->delay_s + 0.5e-3, 4e-3, 0.05e-3);
}

// Clipping is a run held flat where the signal was heading past it: a noise-free sine
// command recorded to 4 decimals sits at its amplitude for a few samples at every peak,
// and passes; the same sine clipped at 90 % of it is refused, naming the channel and sample.
TEST_F(LabExports, ANoiseFreeSineAtItsAmplitudePassesAndTheSameSineClippedIsRefused) {
  auto record = [&](double clip_at) {
    std::string t = "time,xc\ns,mm\n";
    for (std::size_t k = 0; k < 20000; ++k) {
      const double s = static_cast<double>(k) / 1000.0;
      double v = 2.0 * std::sin(2.0 * std::numbers::pi * 0.5 * s);
      v = std::clamp(v, -clip_at, clip_at);
      char b[32];
      std::snprintf(b, sizeof b, "%.4f", v);
      t += num(s) + "," + b + "\n";
    }
    return t;
  };
  LabDataSpec s;
  s.file = write("sine.csv", record(2.0));
  s.channels = {ChannelSpec("xc", "xc", Role::kReference)};
  const LabRecord ok = identify::read_lab_data(s);
  std::size_t at_max = 0;
  for (double v : ok.channel("xc").si) at_max += v == 2e-3;
  EXPECT_GT(at_max, 20u) << "the test's sine does not sit at its amplitude";
  s.file = write("clipped.csv", record(1.8));
  try {
    (void)identify::read_lab_data(s);
    ADD_FAILURE() << "a clipped sine read";
  } catch (const LabDataError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("channel 'xc' is clipped: held at its maximum"), std::string::npos) << m;
    EXPECT_NE(m.find("from sample "), std::string::npos) << m;
  }
  // At the recorder's stated full scale.
  s.file = write("sine.csv", record(2.0));
  s.channels = {ChannelSpec("xc", "xc", Role::kReference, "", 1.0, std::nullopt, 2.0)};
  try {
    (void)identify::read_lab_data(s);
    ADD_FAILURE() << "a value at the full scale read";
  } catch (const LabDataError& e) {
    EXPECT_NE(std::string(e.what()).find("at the recorder's full scale of 2"), std::string::npos) << e.what();
  }
}

TEST(LabDetrend, RemovesTheMeanOrTheLineAndKeepsWhatItRemoved) {
  std::vector<double> x{1.0, 3.0, 5.0, 7.0};
  identify::remove_trend(x.data(), x.size(), Detrend::kLinear);
  for (double v : x) EXPECT_NEAR(v, 0.0, 1e-15);
  std::vector<double> y{1.0, 2.0, 6.0};
  identify::remove_trend(y.data(), y.size(), Detrend::kMean);
  EXPECT_NEAR(y[0], -2.0, 1e-15);
  EXPECT_NEAR(y[2], 3.0, 1e-15);
}

// Sensor offsets, which a lab removes first, change neither the modes nor the fit percent:
// the modal fit of a record with offsets of half the base accelerometer's RMS on it and -0.3
// of the floor's on the floor's equals, within a point of fit percent, the fit of the
// record without them, both read as CSV with nothing set (a sensor's mean is removed by
// default).
TEST_F(LabExports, SensorOffsetsLeaveTheFitPercentWithinAPoint) {
  identify::SyntheticSpecimen s;
  s.fs_hz = 256.0;
  s.duration_s = 60.0;
  s.band_hi_hz = 40.0;
  identify::SpecimenTruth truth;
  const LabRecord made = identify::synthetic_specimen_record(s, &truth);
  auto rms = [&](const char* name) {
    double ss = 0.0;
    for (double v : made.channel(name).si) ss += v * v;
    return std::sqrt(ss / static_cast<double>(made.samples));
  };
  const double base_offset = 0.5 * rms("base"), floor_offset = -0.3 * rms("floor3");
  auto as_csv = [&](const std::string& name, double base_shift, double floor_shift) {
    std::ostringstream o;
    o.precision(17);
    o << "time,base,floor3\ns,m/s2,m/s2\n";
    for (std::size_t k = 0; k < made.samples; ++k)
      o << static_cast<double>(k) / made.fs_hz << "," << made.channel("base").si[k] + base_shift << ","
        << made.channel("floor3").si[k] + floor_shift << "\n";
    LabDataSpec d;
    d.file = write(name, o.str());
    d.channels = {ChannelSpec("base", "base", Role::kAcceleration), ChannelSpec("floor3", "floor3", Role::kAcceleration)};
    return d;
  };
  identify::ModalSpec m;
  m.modes = 3;
  m.common.input = "base";
  m.common.outputs = {"floor3"};
  m.common.band_lo_hz = 0.5;
  m.common.band_hi_hz = 40.0;
  m.common.segment_s = 4.0;
  const LabRecord clean = identify::read_lab_data(as_csv("clean.csv", 0.0, 0.0));
  const LabRecord offset = identify::read_lab_data(as_csv("offset.csv", base_offset, floor_offset));
  EXPECT_NEAR(offset.channel("base").offset, base_offset + clean.channel("base").offset, 1e-9);
  const identify::FitResult a = identify::fit_modal(clean, m);
  const identify::FitResult b = identify::fit_modal(offset, m);
  ASSERT_TRUE(a.solve.converged);
  ASSERT_TRUE(b.solve.converged);
  EXPECT_NEAR(a.outputs[0].fit_percent, b.outputs[0].fit_percent, 1.0);
  EXPECT_GT(b.outputs[0].fit_percent, 80.0);
  EXPECT_NEAR(a.modes[0].frequency_hz, b.modes[0].frequency_hz, 1e-3 * a.modes[0].frequency_hz);
  // With nothing removed, the offsets sit in the fit and its comparison.
  LabDataSpec none = as_csv("none.csv", base_offset, floor_offset);
  for (ChannelSpec& c : none.channels) c.detrend = Detrend::kNone;
  const identify::FitResult c = identify::fit_modal(identify::read_lab_data(none), m);
  EXPECT_LT(c.outputs[0].fit_percent, a.outputs[0].fit_percent - 5.0);
}

}  // namespace
}  // namespace shakearray
