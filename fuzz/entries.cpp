#include "entries.hpp"

#include <stdexcept>
#include <string>
#include <string_view>

#include "shakearray/core/config.hpp"
#include "shakearray/core/motion.hpp"
#include "shakearray/core/record.hpp"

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
    (void)c.resolved_json();
  } catch (const ConfigError&) {
  } catch (const std::invalid_argument&) {
  } catch (const std::runtime_error&) {
  }
}

}  // namespace shakearray::fuzz
