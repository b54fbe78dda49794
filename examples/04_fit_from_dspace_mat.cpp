// 04: a fit from a dSPACE ControlDesk recording (.mat): channels picked from the recorder's
// struct by their Name or their Path, as ControlDesk writes them, and fitted as in example
// 03. (Python twin: 04_fit_from_dspace_mat.py.)
//
// The recording is datasets/lab/dspace_chirp_synthetic.mat (MATLAB v7, made from the MTS
// export by datasets/lab/make_dspace_chirp.m: the same samples, in mm and N). Its variable
// chirp_run_001 holds X (the time) and Y(1..3) with Name, Path and Data. Checks: the fit finds
// the truth (gain 1.01, 7 Hz, 3.5 ms beyond the hold), and the command picked by Path gives
// the same fit as by Name.
#include <cmath>
#include <cstdio>
#include <string>

#include "shakearray/experiments/runs/identify_run.hpp"

namespace sa = shakearray;

namespace {
nlohmann::json fit_with_command(const std::string& column) {
  sa::Config c;
  c.merge_text(R"(
[identify]
data = "lab/dspace_chirp_synthetic.mat"
kind = "transfer"
input = "xc"
outputs = ["x"]
poles = 1
band_hz = [0.5, 20.0]
[identify.channels.xc]
column = ")" + column + R"("
role = "reference"
unit = "mm"
[identify.channels.x]
column = "x_meas"
role = "displacement"
unit = "mm"
)",
               "example 04");
  return sa::fit_json(sa::run_identify(c));
}
}  // namespace

int main() {
  const nlohmann::json by_name = fit_with_command("x_cmd");
  const nlohmann::json by_path = fit_with_command("Model Root/Controller/Command [mm]");
  const double gain = by_name["gain"], pole_hz = by_name["poles"][0]["frequency_hz"], delay_s = by_name["delay_s"];
  std::printf("fit: gain %.4f (truth 1.01), pole %.3f Hz (7), delay %.2f ms beyond the hold (3.5); %s, %zu samples\n",
              gain, pole_hz, 1e3 * delay_s, by_name["data"]["format"].get<std::string>().c_str(),
              by_name["data"]["samples"].get<std::size_t>());
  const bool ok = std::abs(gain / 1.01 - 1.0) < 0.005 && std::abs(pole_hz / 7.0 - 1.0) < 0.01 &&
                  std::abs(delay_s - 0.0035) < 0.25e-3 && by_path["gain"] == by_name["gain"] &&
                  by_path["delay_s"] == by_name["delay_s"];
  std::printf("example 04: %s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
