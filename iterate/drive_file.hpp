#pragma once
// The drive file of `shakearray iterate` (DIR/drive.csv), which `simulate.drive` plays back:
// a header row `t_s` then, per table i, `table{i}.drive_acceleration_m_s2`,
// `table{i}.drive_velocity_m_s`, `table{i}.drive_displacement_m`; then one row per
// controller tick, comma-separated finite numbers, t_s rising by 1 / fs.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "shakearray/core/motion.hpp"

namespace shakearray::iterate {

/// The header's columns after t_s.
[[nodiscard]] std::vector<std::string> drive_columns(int n_tables);

/// The drive of every table from the file's text (`name` names it in messages). Throws
/// std::runtime_error naming the name and line: another header (another table count), a
/// value that is not a finite number, a short or long row, a time step other than 1 / fs,
/// fewer than 2 rows.
[[nodiscard]] std::vector<Reference> parse_drive(std::string_view text, const std::string& name, int n_tables,
                                                 double fs_hz);

/// The drive file of `simulate.drive` (the format above) read from `path`. Throws
/// std::runtime_error naming the file (and line).
[[nodiscard]] std::vector<Reference> load_drive_file(const std::filesystem::path& path, int n_tables, double fs_hz);

}  // namespace shakearray::iterate
