// Lab records in (identify/lab_data.hpp): CSV, MTS text and .mat (plain and dSPACE, v5 and
// v7.3, written here with libmatio), units and scales, and every check's message.
#include <gtest/gtest.h>
#include <matio.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "shakearray/identify/lab_data.hpp"
#include "temp_folder.hpp"

namespace shakearray {
namespace {

namespace fs = std::filesystem;
using identify::ChannelSpec;
using identify::Detrend;
using identify::LabDataError;
using identify::LabDataSpec;
using identify::Role;

class LabData : public TempFolderTest {
 protected:
  LabData() : TempFolderTest("lab") {}
  fs::path write(const std::string& name, const std::string& text) const {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  // A 200-sample record at 100 Hz: t, a sine in g, a cosine in kN.
  std::string csv_text(char delim = ',') const {
    std::string s = std::string("time") + delim + "acc" + delim + "force\n";
    for (int k = 0; k < 200; ++k) {
      const double t = k * 0.01;
      s += std::to_string(t) + delim + std::to_string(std::sin(2.0 * M_PI * 3.0 * t)) + delim +
           std::to_string(2.0 * std::cos(2.0 * M_PI * 3.0 * t)) + "\n";
    }
    return s;
  }
  static LabDataSpec spec(const fs::path& file) {
    LabDataSpec s;
    s.file = file;
    s.channels = {{"a", "acc", Role::kAcceleration, "g", 1.0}, {"f", "force", Role::kForce, "kN", 0.5}};
    return s;
  }
  std::string error_of(const LabDataSpec& s) const {
    try {
      (void)identify::read_lab_data(s);
    } catch (const LabDataError& e) {
      return e.what();
    }
    return "(no error)";
  }
};

TEST_F(LabData, CsvWithUnitsAndScales) {
  const auto rec = identify::read_lab_data(spec(write("r.csv", csv_text())));
  EXPECT_EQ(rec.samples, 200u);
  EXPECT_NEAR(rec.fs_hz, 100.0, 1e-6);
  EXPECT_NEAR(rec.channel("a").si[25], 9.80665 * std::sin(2.0 * M_PI * 3.0 * 0.25), 1e-4);
  EXPECT_NEAR(rec.channel("f").si[0], 2.0 * 1e3 * 0.5, 1e-9);  // 2 kN, scale 0.5 -> 1000 N
  EXPECT_LT(rec.jitter_worst, 1e-3);
}

TEST_F(LabData, AReferenceTakesAUnitOfAnyQuantity) {
  LabDataSpec s = spec(write("r.csv", csv_text()));
  s.channels = {{"ref", "acc", Role::kReference, "mm", 1.0}};  // a displacement command
  const auto rec = identify::read_lab_data(s);
  EXPECT_EQ(rec.channel("ref").quantity, identify::Quantity::kLength);
  EXPECT_NEAR(rec.channel("ref").si[25], 1e-3 * std::sin(2.0 * M_PI * 3.0 * 0.25), 1e-9);
}

TEST_F(LabData, MtsTextWithHeaderLinesAndAUnitsLine) {
  std::string text = "MTS 793 Data Export\nStation: table 1\nTest: sine sweep\n";
  text += "Time\tTable Acc\tActuator Force\ns\tg\tkN\n";
  for (int k = 0; k < 200; ++k) {
    const double t = k * 0.01;
    text += std::to_string(t) + "\t" + std::to_string(std::sin(t * 10.0)) + "\t" + std::to_string(std::cos(t * 10.0)) + "\n";
  }
  LabDataSpec s;
  s.file = write("export.txt", text);
  s.time_column = "Time";
  s.channels = {{"a", "Table Acc", Role::kAcceleration, "", 1.0, Detrend::kNone}, {"f", "Actuator Force", Role::kForce, "", 1.0, Detrend::kNone}};
  const auto rec = identify::read_lab_data(s);
  EXPECT_EQ(rec.format, "mts");
  EXPECT_EQ(rec.channel("a").unit, "g");  // from the units line
  EXPECT_NEAR(rec.channel("f").si[0], 1e3, 1e-9);
}

void write_vector(mat_t* mat, const char* name, const std::vector<double>& v) {
  std::size_t dims[2] = {v.size(), 1};
  matvar_t* var = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, const_cast<double*>(v.data()), 0);
  ASSERT_NE(var, nullptr);
  Mat_VarWrite(mat, var, MAT_COMPRESSION_NONE);
  Mat_VarFree(var);
}

matvar_t* string_var(const std::string& s) {
  std::size_t dims[2] = {1, s.size()};
  return Mat_VarCreate(nullptr, MAT_C_CHAR, MAT_T_UINT8, 2, dims, const_cast<char*>(s.data()), 0);
}

matvar_t* double_var(const std::vector<double>& v) {
  std::size_t dims[2] = {1, v.size()};
  return Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, const_cast<double*>(v.data()), 0);
}

TEST_F(LabData, MatPlainVariablesV5AndV73) {
  std::vector<double> t(300), a(300);
  for (std::size_t k = 0; k < t.size(); ++k) t[k] = static_cast<double>(k) / 200.0, a[k] = std::sin(0.1 * static_cast<double>(k));
  for (auto version : {MAT_FT_MAT5, MAT_FT_MAT73}) {
    const fs::path p = dir_ / (version == MAT_FT_MAT5 ? "v5.mat" : "v73.mat");
    mat_t* mat = Mat_CreateVer(p.c_str(), nullptr, version);
    ASSERT_NE(mat, nullptr) << "libmatio cannot write " << p;
    write_vector(mat, "time", t);
    write_vector(mat, "acc", a);
    Mat_Close(mat);
    LabDataSpec s;
    s.file = p;
    s.channels = {{"a", "acc", Role::kAcceleration, "m/s2", 1.0, Detrend::kNone}};
    const auto rec = identify::read_lab_data(s);
    EXPECT_EQ(rec.samples, 300u) << p;
    EXPECT_NEAR(rec.fs_hz, 200.0, 1e-9) << p;
    EXPECT_DOUBLE_EQ(rec.channel("a").si[7], a[7]) << p;
  }
  // A v7.3 file cut short: one line, and nothing from HDF5 on stderr (it printed 14 lines).
  std::ifstream in(dir_ / "v73.mat", std::ios::binary);
  const std::string whole((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  LabDataSpec cut;
  cut.file = write("cut73.mat", whole.substr(0, whole.size() / 2));
  cut.channels = {{"a", "acc", Role::kAcceleration, "m/s2", 1.0, Detrend::kNone}};
  testing::internal::CaptureStderr();
  const std::string e = error_of(cut);
  const std::string printed = testing::internal::GetCapturedStderr();
  EXPECT_EQ(printed, "");
  EXPECT_NE(e.find("cut73.mat: the .mat file holds no variable libmatio can read (it may be cut short or damaged)"),
            std::string::npos)
      << e;
}

// The dSPACE ControlDesk recorder layout: a struct holding X (the time) and Y, whose
// elements carry Name, Path and Data.
struct DspaceChannel {
  std::string name, path;
  std::vector<double> data;
};
void write_dspace(const fs::path& p, const std::vector<double>& t, const std::vector<DspaceChannel>& channels) {
  mat_t* mat = Mat_CreateVer(p.c_str(), nullptr, MAT_FT_MAT5);
  ASSERT_NE(mat, nullptr);
  const char* top_fields[] = {"X", "Y", "Description"};
  const char* x_fields[] = {"Name", "Data"};
  const char* y_fields[] = {"Name", "Path", "Data"};
  std::size_t one[2] = {1, 1}, many[2] = {1, channels.size()};
  matvar_t* X = Mat_VarCreateStruct("X", 2, one, x_fields, 2);
  Mat_VarSetStructFieldByName(X, "Name", 0, string_var("Time"));
  Mat_VarSetStructFieldByName(X, "Data", 0, double_var(t));
  matvar_t* Y = Mat_VarCreateStruct("Y", 2, many, y_fields, 3);
  for (std::size_t i = 0; i < channels.size(); ++i) {
    Mat_VarSetStructFieldByName(Y, "Name", i, string_var(channels[i].name.c_str()));
    Mat_VarSetStructFieldByName(Y, "Path", i, string_var(channels[i].path.c_str()));
    Mat_VarSetStructFieldByName(Y, "Data", i, double_var(channels[i].data));
  }
  matvar_t* top = Mat_VarCreateStruct("test_run_042", 2, one, top_fields, 3);
  Mat_VarSetStructFieldByName(top, "X", 0, X);
  Mat_VarSetStructFieldByName(top, "Y", 0, Y);
  Mat_VarSetStructFieldByName(top, "Description", 0, string_var("sine"));
  Mat_VarWrite(mat, top, MAT_COMPRESSION_NONE);
  Mat_VarFree(top);
  Mat_Close(mat);
}

// A v5 .mat written byte by byte (not by libmatio, which would not write a damaged one):
// double row vectors, each claiming `claimed` values (or its own length) and holding `data`.
struct RawVar {
  std::string name;
  std::vector<double> data;
  std::int32_t claimed = -1;
};
std::string raw_v5(const std::vector<RawVar>& vars) {
  const auto u32 = [](std::uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
  const auto pad = [](std::string b) { return b + std::string((8 - b.size() % 8) % 8, '\0'); };
  std::string out = "MATLAB 5.0 MAT-file, written by the tests";
  out.resize(116, ' ');
  out += std::string(8, '\0') + std::string("\x00\x01", 2) + "IM";
  for (const RawVar& v : vars) {
    std::string body = u32(6) + u32(8) + u32(6) + u32(0);  // array flags: class double
    body += u32(5) + u32(8) + u32(1) + u32(static_cast<std::uint32_t>(v.claimed >= 0 ? v.claimed : static_cast<std::int32_t>(v.data.size())));
    body += u32(1) + u32(static_cast<std::uint32_t>(v.name.size())) + pad(v.name);
    body += u32(9) + u32(static_cast<std::uint32_t>(8 * v.data.size())) +
            std::string(reinterpret_cast<const char*>(v.data.data()), 8 * v.data.size());
    out += u32(14) + u32(static_cast<std::uint32_t>(body.size())) + body;
  }
  return out;
}

// libmatio allocates and reads what a variable claims: a file claiming 2^31 values (16 GiB)
// in 8 KB, or a variable holding fewer values than it claims (read from the next variable's
// bytes), is refused before any value is read, naming the variable.
TEST_F(LabData, AMatVariableClaimingMoreThanItHoldsIsRefusedBeforeItIsRead) {
  std::vector<double> t(300), a(300);
  for (std::size_t k = 0; k < t.size(); ++k) t[k] = static_cast<double>(k) / 200.0, a[k] = std::sin(0.1 * static_cast<double>(k));
  LabDataSpec s;
  s.channels = {{"a", "acc", Role::kAcceleration, "m/s2", 1.0, Detrend::kNone}};
  s.file = write("whole.mat", raw_v5({{"time", t}, {"acc", a}}));
  EXPECT_EQ(identify::read_lab_data(s).channel("a").si[7], a[7]);  // the writer is right
  s.file = write("huge.mat", raw_v5({{"time", t, 2147483647}, {"acc", a}}));
  EXPECT_EQ(error_of(s), s.file.string() + ": the .mat file is damaged: variable 'time' claims 2147483647 values but holds 300");
  s.file = write("short.mat", raw_v5({{"time", t}, {"acc", std::vector<double>(a.begin(), a.begin() + 150), 300}}));
  EXPECT_EQ(error_of(s), s.file.string() + ": the .mat file is damaged: variable 'acc' claims 300 values but holds 150");
  // An element past the end of the file (the file cut short).
  const std::string whole = raw_v5({{"time", t}, {"acc", a}});
  s.file = write("cut.mat", whole.substr(0, whole.size() - 100));
  EXPECT_NE(error_of(s).find("the .mat file is damaged: an element at byte "), std::string::npos) << error_of(s);
  EXPECT_NE(error_of(s).find("past the end of the file"), std::string::npos) << error_of(s);
}

TEST_F(LabData, MatDspaceRecorderLayoutByNameAndPath) {
  std::vector<double> t(256), a(256), d(256);
  for (std::size_t k = 0; k < t.size(); ++k) {
    t[k] = static_cast<double>(k) / 1024.0;
    a[k] = std::sin(0.3 * static_cast<double>(k));
    d[k] = 1e-3 * std::cos(0.3 * static_cast<double>(k));
  }
  const fs::path p = dir_ / "dspace.mat";
  write_dspace(p, t, {{"acc_table", "Model Root/Sensors/acc_table", a}, {"disp", "Model Root/Sensors/disp", d}});
  LabDataSpec s;
  s.file = p;  // time = "time" finds X.Data
  s.channels = {{"a", "acc_table", Role::kAcceleration, "m/s2", 1.0, Detrend::kNone},
                {"x", "Model Root/Sensors/disp", Role::kDisplacement, "m", 1.0, Detrend::kNone}};
  const auto rec = identify::read_lab_data(s);
  EXPECT_NEAR(rec.fs_hz, 1024.0, 1e-6);
  EXPECT_DOUBLE_EQ(rec.channel("a").si[5], a[5]);
  EXPECT_DOUBLE_EQ(rec.channel("x").si[9], d[9]);
  s.channels = {{"a", "acc_tabel", Role::kAcceleration, "m/s2", 1.0}};
  const std::string e = error_of(s);
  EXPECT_NE(e.find("no variable or dSPACE channel 'acc_tabel'"), std::string::npos) << e;
  EXPECT_NE(e.find("acc_table"), std::string::npos) << e;  // lists what there is
  // One Name under two Paths: by the Name alone it is ambiguous, by Path/Name it is not.
  const fs::path twice = dir_ / "twice.mat";
  write_dspace(twice, t, {{"acc", "Rig/Table", a}, {"acc", "Rig/Specimen", d}});
  s.file = twice;
  s.channels = {{"a", "acc", Role::kAcceleration, "m/s2", 1.0, Detrend::kNone}};
  EXPECT_NE(error_of(s).find("2 channels are named 'acc' (Y(1) at 'Rig/Table', Y(2) at 'Rig/Specimen'): give the column as "
                             "Path/Name"),
            std::string::npos)
      << error_of(s);
  s.channels = {{"a", "Rig/Specimen/acc", Role::kAcceleration, "m/s2", 1.0, Detrend::kNone}};
  EXPECT_DOUBLE_EQ(identify::read_lab_data(s).channel("a").si[9], d[9]);
}

TEST_F(LabData, EveryCheckNamesTheChannelAndTheSample) {
  auto with = [&](const std::string& name, int line, const std::string& replacement) {
    std::string text = csv_text();
    std::size_t pos = 0;
    for (int i = 0; i < line; ++i) pos = text.find('\n', pos) + 1;
    const std::size_t end = text.find('\n', pos);
    text.replace(pos, end - pos, replacement);
    return spec(write(name, text));
  };
  // Row 51 (file line 52) is sample 51.
  EXPECT_NE(error_of(with("back.csv", 51, "0.3,0.1,0.2")).find("not increasing at sample 51 (line 52)"), std::string::npos)
      << error_of(with("back.csv", 51, "0.3,0.1,0.2"));
  EXPECT_NE(error_of(with("nan.csv", 51, "0.5,nan,0.2")).find("channel 'a' is NaN at sample 51"), std::string::npos)
      << error_of(with("nan.csv", 51, "0.5,nan,0.2"));
  EXPECT_NE(error_of(with("txt.csv", 51, "0.5,abc,0.2")).find("txt.csv:52: column 'acc': 'abc' is not a number"),
            std::string::npos);
  // A gap: the time jumps 0.5 s.
  std::string gap = "time,acc,force\n";
  for (int k = 0; k < 200; ++k) gap += std::to_string(k * 0.01 + (k >= 100 ? 0.5 : 0.0)) + "," + std::to_string(std::sin(k * 0.2)) + ",1\n";
  EXPECT_NE(error_of(spec(write("gap.csv", gap))).find("has a gap of 0.51 s"), std::string::npos) << error_of(spec(write("gap.csv", gap)));
  // Clipping: the sine cut at 0.8 g.
  std::string clip = "time,acc,force\n";
  for (int k = 0; k < 200; ++k)
    clip += std::to_string(k * 0.01) + "," + std::to_string(std::min(0.8, std::sin(k * 0.2))) + "," + std::to_string(std::cos(k * 0.3)) + "\n";
  EXPECT_NE(error_of(spec(write("clip.csv", clip))).find("channel 'a' is clipped"), std::string::npos)
      << error_of(spec(write("clip.csv", clip)));
  // A missing column lists the columns there are; a unit that does not parse; a wrong quantity.
  LabDataSpec s = spec(write("r.csv", csv_text()));
  s.channels[0].column = "accel";
  EXPECT_NE(error_of(s).find("no column 'accel' (the columns are: time, acc, force)"), std::string::npos) << error_of(s);
  s = spec(write("r.csv", csv_text()));
  s.channels[0].unit = "furlongs";
  EXPECT_NE(error_of(s).find("channel 'a': unit 'furlongs' does not parse"), std::string::npos) << error_of(s);
  s.channels[0].unit = "kN";
  EXPECT_NE(error_of(s).find("unit 'kN' measures force; a channel of role acceleration needs a unit of acceleration"), std::string::npos) << error_of(s);
}

// Values a fit's squares and sums cannot hold (issue 31's crash: a 1e308 sample turned the
// fit's numbers into NaN inside Ceres' covariance), refused before any fit, naming the
// channel, the sample and the limit; and scales that make them.
TEST_F(LabData, ValuesBeyondTheFitsRangeAreRefusedNamingTheSample) {
  auto with = [&](const std::string& name, const std::string& replacement) {
    std::string text = csv_text();
    std::size_t pos = 0;
    for (int i = 0; i < 51; ++i) pos = text.find('\n', pos) + 1;
    text.replace(pos, text.find('\n', pos) - pos, replacement);
    return spec(write(name, text));
  };
  for (const auto& [big, shown] : std::vector<std::pair<std::string, std::string>>{
           {"1e308", "1e+308 g (inf"}, {"1e200", "1e+200 g (9.80665e+200"}, {"-1e150", "-1e+150 g (-9.80665e+150"}}) {
    const std::string e = error_of(with("big.csv", "0.5," + big + ",0.2"));
    EXPECT_NE(e.find("channel 'a' is " + shown), std::string::npos) << e;
    EXPECT_NE(e.find("m/s^2) at sample 51 (line 52), beyond the 1e+100 m/s^2 a fit takes"), std::string::npos) << e;
  }
  // The largest value of a channel in range, but at the limit's edge, is taken.
  EXPECT_EQ(error_of(with("edge.csv", "0.5,1e98,0.2")), "(no error)");
  LabDataSpec s = spec(write("r.csv", csv_text()));
  for (double scale : {1e308, 1e-308, 1e16, 0.0}) {
    s.channels[1].scale = scale;
    EXPECT_NE(error_of(s).find("identify.channels.f.scale = "), std::string::npos) << error_of(s);
    EXPECT_NE(error_of(s).find("must be finite, with a magnitude in [1e-15, 1e+15]"), std::string::npos) << error_of(s);
  }
  // A channel whose every value is tiny in SI (a unit of 1e-110 m/s^2 a count, say).
  s = spec(write("r.csv", csv_text()));
  std::string tiny = "time,acc,force\n";
  for (int k = 0; k < 200; ++k) tiny += std::to_string(k * 0.01) + "," + std::to_string(std::sin(k * 0.2)) + "e-110,1\n";
  s = spec(write("tiny.csv", tiny));
  EXPECT_NE(error_of(s).find("channel 'a' is at most "), std::string::npos) << error_of(s);
  EXPECT_NE(error_of(s).find("below the 1e-100 a fit takes"), std::string::npos) << error_of(s);
}

// What labs' exports hold that misled the reader: a byte-order mark (shown invisibly in the
// first column's name), lines ended by a lone CR (0 samples), quoted names holding the
// separator (split in two), a NUL in a value (which cut the message), and a units row with
// a unit that does not parse (taken for the names: "no column 'Time'").
TEST_F(LabData, ExportsAsLabsWriteThemAreReadOrRefusedByName) {
  const std::string text = csv_text();
  LabDataSpec s = spec(write("bom.csv", "\xEF\xBB\xBF" + text));
  s.time_column = "time";
  EXPECT_EQ(identify::read_lab_data(s).samples, 200u);
  std::string cr = text;
  std::replace(cr.begin(), cr.end(), '\n', '\r');
  s.file = write("cr.csv", cr);
  EXPECT_EQ(identify::read_lab_data(s).samples, 200u);
  std::string quoted = text;
  quoted.replace(0, quoted.find('\n'), "time,\"acc, table 1 \"\"A\"\"\",force");
  s.file = write("quoted.csv", quoted);
  s.channels[0].column = "acc, table 1 \"A\"";
  EXPECT_EQ(identify::read_lab_data(s).channel("a").si.size(), 200u);
  s = spec(write("nul.csv", text.substr(0, text.find('\n') + 1) + std::string("0,1\0" "2,3\n", 8) +
                                text.substr(text.find('\n', text.find('\n') + 1) + 1)));
  EXPECT_NE(error_of(s).find("nul.csv:2: column 'acc': '1\\x002' is not a number"), std::string::npos) << error_of(s);
  // A units row under the header, in CSV and in an MTS export, with one unit that does not parse.
  std::string units = text;
  units.insert(units.find('\n') + 1, "s,furlongs,kN\n");
  s = spec(write("units.csv", units));
  s.channels[0].unit = "";
  EXPECT_NE(error_of(s).find("channel 'a': unit 'furlongs' does not parse"), std::string::npos) << error_of(s);
  std::string mts = "MTS export\n" + units;
  std::replace(mts.begin(), mts.end(), ',', '\t');
  s = spec(write("units.txt", mts));
  s.channels[0].unit = "";
  EXPECT_NE(error_of(s).find("channel 'a': unit 'furlongs' does not parse"), std::string::npos) << error_of(s);
}

TEST(LabUnits, FactorsToSi) {
  EXPECT_DOUBLE_EQ(identify::parse_unit("mm").to_si, 1e-3);
  EXPECT_DOUBLE_EQ(identify::parse_unit("g").to_si, 9.80665);
  EXPECT_DOUBLE_EQ(identify::parse_unit("bar").to_si, 1e5);
  EXPECT_DOUBLE_EQ(identify::parse_unit("MPa").to_si, 1e6);
  EXPECT_DOUBLE_EQ(identify::parse_unit("kN").to_si, 1e3);
  EXPECT_EQ(identify::parse_unit("V").quantity, identify::Quantity::kDrive);
  EXPECT_THROW((void)identify::parse_unit("mN"), LabDataError);  // ambiguous once lowered
  EXPECT_THROW((void)identify::parse_role("velocity"), LabDataError);
}

}  // namespace
}  // namespace shakearray
