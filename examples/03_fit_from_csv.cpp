// 03: a fit from your DAQ's CSV: the channels mapped by name, unit and scale, a transfer
// fitted from the command to the measured displacement, and the fit checked against the
// record's known truth. (Python twin: 03_fit_from_csv.py.)
//
// The CSV is made here from the shipped MTS export (datasets/lab/mts_daq_chirp_synthetic.txt,
// synthetic, its truth in datasets/SOURCES.md): a time column and the two channels in mm, as
// a lab's CSV would hold them. Truth: gain 1.01, a first-order lag at 7 Hz, a 4-sample delay
// at 1 kHz. Checks: the fit finds them (gain within 0.5 %, the pole within 1 %, the delay
// within a quarter sample).
#include <stdlib.h>  // mkdtemp

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "shakearray/core/resources.hpp"
#include "shakearray/experiments/runs/identify_run.hpp"

namespace sa = shakearray;
namespace fs = std::filesystem;

int main() {
  std::string folder = (fs::temp_directory_path() / "shakearray_example_03_XXXXXX").string();
  if (!mkdtemp(folder.data())) return std::puts("example 03: FAILED (no temporary folder)"), 1;
  const fs::path csv = fs::path(folder) / "chirp.csv";
  {
    // The MTS export's rows: "n, date time, CHANNEL0, CHANNEL1, CHANNEL2[, events]", volts at
    // 10 mm/V, 1 ms apart, after 8 lines of header and names.
    std::ifstream in(sa::data_path("lab/mts_daq_chirp_synthetic.txt"));
    std::ofstream out(csv);
    out << "time_s,command_mm,displacement_mm\n";
    std::string line;
    for (int k = 0; k < 8; ++k) std::getline(in, line);
    for (int n = 0; std::getline(in, line); ++n) {
      double x = 0.0, force = 0.0, xc = 0.0;
      if (std::sscanf(line.c_str(), "%*d, %*[^,], %lf, %lf, %lf", &x, &force, &xc) != 3) continue;
      out << n * 1e-3 << "," << 10.0 * xc << "," << 10.0 * x << "\n";
    }
  }
  sa::Config c;
  c.merge_text(R"(
[identify]
data = ")" + csv.string() + R"("
time = "time_s"
kind = "transfer"
input = "xc"
outputs = ["x"]
poles = 1
band_hz = [0.5, 20.0]
[identify.channels.xc]
column = "command_mm"
role = "reference"
unit = "mm"
[identify.channels.x]
column = "displacement_mm"
role = "displacement"
unit = "mm"
)",
               "example 03");
  const nlohmann::json fit = sa::fit_json(sa::run_identify(c));
  fs::remove_all(folder);
  const double gain = fit["gain"], pole_hz = fit["poles"][0]["frequency_hz"], delay_s = fit["delay_s"];
  // The delay beyond the zero-order hold's half sample: 4 samples in all, 3.5 ms beyond it.
  std::printf("fit: gain %.4f (truth 1.01), pole %.3f Hz (7), delay %.2f ms beyond the hold (3.5)\n", gain, pole_hz,
              1e3 * delay_s);
  const bool ok = std::abs(gain / 1.01 - 1.0) < 0.005 && std::abs(pole_hz / 7.0 - 1.0) < 0.01 &&
                  std::abs(delay_s - 0.0035) < 0.25e-3;
  std::printf("example 03: %s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
