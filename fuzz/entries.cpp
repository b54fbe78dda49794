#include "entries.hpp"

#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <vector>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

#include "shakearray/core/config.hpp"
#include "shakearray/core/motion.hpp"
#include "shakearray/core/record.hpp"
#include "shakearray/experiments/suite/suite.hpp"
#include "shakearray/identify/identify.hpp"
#include "shakearray/identify/lab_data.hpp"
#include "shakearray/iterate/drive_file.hpp"
#include "shakearray/identify/options.hpp"
#include "shakearray/iterate/options.hpp"
#include "shakearray/tune/options.hpp"

namespace shakearray::fuzz {

void record(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  for (const char* format : {"auto", "at2", "time_value", "csv", "columns"})
    for (const char* unit : {"", "g"}) {
      RecordSpec spec;
      spec.path = "fuzz-input";
      spec.format = format;
      spec.unit = unit;
      try {
        const GroundMotion g = parse_record(spec, text);
        // What a run does next with a record: the step and taper checks (no resampling:
        // that is the time view's, and bounded by those checks).
        check_record_step(g, MotionProcessing{});
      } catch (const std::runtime_error&) {
      } catch (const std::invalid_argument&) {
      }
    }
}

void config(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  Config c;
  try {
    c.merge_text(text, "fuzz-input");
    (void)c.model();
    (void)c.frequency_grid();
    (void)c.simulation_options();
    (void)c.motion_processing();
    (void)c.compensator_spec();
    (void)c.measured_signals();
    (void)c.simulation_output();
    (void)identify::read_identify_options(c);
    (void)iterate::read_iterate_options(c);
    (void)tune::read_tune_options(c);
    (void)c.plant_change();
    (void)c.resolved_json();
  } catch (const ConfigError&) {
  } catch (const std::invalid_argument&) {
  } catch (const std::runtime_error&) {
  }
  // The same text as a compensator's model file (compensator.model, fit.toml).
  try {
    Config m;
    m.merge_model_text(text, "fuzz-input");
    (void)m.model();
  } catch (const ConfigError&) {
  } catch (const std::invalid_argument&) {
  } catch (const std::runtime_error&) {
  }
}

void suite(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const SuiteSpec spec = SuiteSpec::parse(text, "fuzz-input", ".");
    if (suite_run_count(spec) <= 200) (void)suite_fingerprint(expand_suite(spec));
  } catch (const ConfigError&) {
  } catch (const std::invalid_argument&) {
  } catch (const std::runtime_error&) {
  }
}

void drive(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  for (int n : {1, 2}) {
    try {
      (void)iterate::parse_drive(text, "fuzz-input", n, 4.0);
    } catch (const std::runtime_error&) {
    }
  }
}

namespace {
identify::LabDataSpec lab_spec(const std::string& file, bool with_time) {
  identify::LabDataSpec spec;
  spec.file = file;
  spec.time_column = with_time ? "1" : "";
  spec.sample_rate_hz = 100.0;
  spec.channels = {{"u", "2", identify::Role::kDrive, "V", 0.1}, {"a", "3", identify::Role::kAcceleration, "", 1.0}};
  return spec;
}
void after_read(const identify::LabRecord& r) {
  if (!r.channels.empty() && r.samples >= 256)
    identify::check_excitation(r.channels[0].si, r.fs_hz, 1.0, 0.4 * r.fs_hz, r.channels[0].name, "the fuzzer");
}
}  // namespace

void lab_text(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  for (const char* format : {"csv", "mts"})
    for (bool with_time : {true, false}) {
      try {
        after_read(identify::parse_lab_text(lab_spec("fuzz-input", with_time), text, format));
      } catch (const std::runtime_error&) {
      } catch (const std::invalid_argument&) {
      }
    }
}

void lab_export(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  // Timed by the default (a usual time name or the header's interval), a date-time, a
  // column by index, and the rate given.
  for (const char* time : {"time", "Date/Time", "1", ""}) {
    identify::LabDataSpec spec = lab_spec("fuzz-input", true);
    spec.time_column = time;
    spec.channels = {{"u", "3", identify::Role::kDrive, "V", 0.1}, {"a", "4", identify::Role::kAcceleration, "", 1.0, std::nullopt, 10.0}};
    for (const char* format : {"mts", "csv"}) {
      try {
        after_read(identify::parse_lab_text(spec, text, format));
      } catch (const std::runtime_error&) {
      } catch (const std::invalid_argument&) {
      }
    }
  }
}

void lab_lvm(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  for (const char* time : {"time", "X_Value", ""}) {
    identify::LabDataSpec spec = lab_spec("fuzz-input", true);
    spec.time_column = time;
    spec.channels = {{"u", "2", identify::Role::kDrive, "V", 0.1}, {"a", "3", identify::Role::kAcceleration, "", 1.0}};
    try {
      after_read(identify::parse_lab_text(spec, text, "lvm"));
    } catch (const std::runtime_error&) {
    } catch (const std::invalid_argument&) {
    }
  }
}

namespace {
// The fuzzer's bytes, read off one at a time (zeros past the end).
struct Bytes {
  const std::uint8_t* p;
  std::size_t n, at = 0;
  std::uint8_t next() { return at < n ? p[at++] : 0; }
  std::string text(std::size_t len) {
    std::string s;
    for (std::size_t i = 0; i < len; ++i) s.push_back(static_cast<char>(next()));
    return s;
  }
};
}  // namespace

void lab_h5(const std::uint8_t* data, std::size_t size) {
  // Structure-aware: the bytes say which datasets to write (path, numeric type, shape,
  // values, a units attribute, a dt attribute), into a valid HDF5 file that the reader then
  // reads. The reader's logic is fuzzed, not libhdf5's own parser of damaged files.
  std::string name = (std::filesystem::temp_directory_path() / "shakearray-fuzz-h5-XXXXXX").string();
  char* path = name.data();
  const int fd = mkstemp(path);
  if (fd < 0) return;
  close(fd);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  Bytes b{data, size};
  std::vector<std::string> paths;
  const hid_t file = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file >= 0) {
    const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    if (b.next() & 1) {
      double dt = 0.0;
      const std::string raw = b.text(8);
      std::memcpy(&dt, raw.data(), 8);
      const hid_t scalar = H5Screate(H5S_SCALAR);
      const hid_t a = H5Acreate2(file, "dt", H5T_NATIVE_DOUBLE, scalar, H5P_DEFAULT, H5P_DEFAULT);
      if (a >= 0) {
        H5Awrite(a, H5T_NATIVE_DOUBLE, &dt);
        H5Aclose(a);
      }
      H5Sclose(scalar);
    }
    const int datasets = 1 + b.next() % 4;
    for (int d = 0; d < datasets; ++d) {
      std::string p = "/" + b.text(1 + b.next() % 12);
      for (char& c : p)
        if (c == '\0') c = '_';
      const std::uint8_t kind = b.next();
      const hsize_t rows = 1 + (static_cast<hsize_t>(b.next()) << 2 | b.next() % 4), cols = 1 + b.next() % 2;
      const hsize_t dims[2] = {rows, cols};
      const int rank = (kind & 8) ? 2 : 1;
      const hid_t type = (kind & 3) == 0 ? H5T_NATIVE_DOUBLE : (kind & 3) == 1 ? H5T_NATIVE_FLOAT : (kind & 3) == 2 ? H5T_NATIVE_INT : H5T_NATIVE_UCHAR;
      const std::size_t count = rank == 2 ? rows * cols : rows;
      std::vector<std::uint8_t> raw(count * H5Tget_size(type));
      for (auto& v : raw) v = b.next();
      const hid_t space = H5Screate_simple(rank, dims, nullptr);
      const hid_t ds = H5Dcreate2(file, p.c_str(), type, space, lcpl, H5P_DEFAULT, H5P_DEFAULT);
      if (ds >= 0) {
        H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, raw.data());
        if (kind & 4) {
          const std::string unit = b.text(b.next() % 8);
          const hid_t str = H5Tcopy(H5T_C_S1);
          H5Tset_size(str, std::max<std::size_t>(unit.size(), 1));
          const hid_t scalar = H5Screate(H5S_SCALAR);
          const hid_t a = H5Acreate2(ds, "units", str, scalar, H5P_DEFAULT, H5P_DEFAULT);
          if (a >= 0) {
            H5Awrite(a, str, unit.empty() ? "" : unit.c_str());
            H5Aclose(a);
          }
          H5Sclose(scalar);
          H5Tclose(str);
        }
        H5Dclose(ds);
        paths.push_back(p);
      }
      H5Sclose(space);
    }
    H5Pclose(lcpl);
    H5Fclose(file);
  }
  if (!paths.empty()) {
    for (const std::string& time : {std::string("time"), paths.back(), std::string()}) {
      identify::LabDataSpec spec = lab_spec(path, true);
      spec.format = "h5";
      spec.time_column = time;
      spec.channels = {{"u", paths.front(), identify::Role::kDrive, "V", 1.0},
                       {"a", paths.size() > 1 ? paths[1] : "/missing", identify::Role::kAcceleration, "", 1.0}};
      try {
        after_read(identify::read_lab_data(spec));
      } catch (const std::runtime_error&) {
      } catch (const std::invalid_argument&) {
      }
    }
  }
  std::remove(path);
}

void identify_pipeline(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  identify::LabDataSpec spec;
  spec.file = "fuzz-input";
  spec.time_column = "1";
  spec.channels = {{"u", "2", identify::Role::kDrive, "V", 0.1},
                   {"a", "3", identify::Role::kAcceleration, "m/s2", 1.0},
                   {"p", "4", identify::Role::kDeltaP, "bar", 1.0},
                   {"s", "5", identify::Role::kAcceleration, "g", 1.0}};
  identify::LabRecord r;
  try {
    r = identify::parse_lab_text(spec, text, "csv");
  } catch (const std::runtime_error&) {
    return;
  } catch (const std::invalid_argument&) {
    return;
  }
  // Every kind on the record, in both domains where the kind has both, with few iterations
  // (the fuzzer wants the checks and the numbers between the stages, not converged fits).
  identify::FitCommon c;
  c.input = "u";
  c.outputs = {"a"};
  c.band_lo_hz = 0.02 * r.fs_hz;
  c.band_hi_hz = 0.4 * r.fs_hz;
  c.segment_s = 64.0 / r.fs_hz;
  c.solver.max_iterations = 5;
  const auto attempt = [](auto&& fit) {
    try {
      (void)fit();
    } catch (const std::runtime_error&) {
    } catch (const std::invalid_argument&) {
    }
  };
  for (identify::Domain d : {identify::Domain::kFrequency, identify::Domain::kTime}) {
    c.domain = d;
    identify::HydraulicSpec h;
    h.common = c;
    h.common.outputs = {"a", "p"};
    attempt([&] { return identify::fit_hydraulic(r, h); });
    identify::ModalSpec m;
    m.common = c;
    m.common.input = "a";
    m.common.outputs = {"s"};
    attempt([&] { return identify::fit_modal(r, m); });
  }
  identify::TransferSpec t;
  t.common = c;
  t.common.domain = identify::Domain::kFrequency;
  attempt([&] { return identify::fit_transfer(r, t); });
}

void lab_mat(const std::uint8_t* data, std::size_t size) {
  // libmatio reads files only: the bytes go to a private temporary file.
  std::string name = (std::filesystem::temp_directory_path() / "shakearray-fuzz-mat-XXXXXX").string();
  char* path = name.data();
  const int fd = mkstemp(path);
  if (fd < 0) return;
  std::FILE* f = fdopen(fd, "wb");
  if (!f) {
    close(fd);
    return;
  }
  if (size > 0) std::fwrite(data, 1, size, f);
  std::fclose(f);
  for (bool with_time : {true, false}) {
    identify::LabDataSpec spec = lab_spec(path, with_time);
    spec.format = "mat";
    spec.time_column = with_time ? "time" : "";
    spec.channels = {{"u", "drive", identify::Role::kDrive, "V", 1.0},
                     {"a", "acc", identify::Role::kAcceleration, "g", 1.0}};
    try {
      after_read(identify::read_lab_data(spec));
    } catch (const std::runtime_error&) {
    } catch (const std::invalid_argument&) {
    }
  }
  std::remove(path);
}

}  // namespace shakearray::fuzz
