#pragma once
// Two suites' results.csv compared as bench/compare_results.py compares them: every text
// field equal, and every number (6 significant digits) within one unit of its 6th digit or
// within 1e-6 of its column's largest magnitude. Results differ between CPUs at the
// rounding level (the tick's SIMD products, core/dense_kernel.hpp), and a value that is
// rounding noise of a larger one, such as the synchronization error of two identical
// tables (1e-10 %), carries no digit of its own.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

namespace shakearray::testing {

inline std::vector<std::vector<std::string>> csv_fields(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::string cur;
    bool quoted = false;
    for (char ch : line) {
      if (ch == '"') quoted = !quoted;
      if (ch == ',' && !quoted) {
        f.push_back(cur);
        cur.clear();
      } else {
        cur += ch;
      }
    }
    f.push_back(cur);
    rows.push_back(f);
  }
  return rows;
}

inline bool csv_number(const std::string& t, double* v) {
  if (t.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(t.c_str(), &end);
  return end == t.c_str() + t.size() && std::isfinite(*v);
}

/// The failures of `actual` against `expected`, one line each ("" if none).
inline std::string results_differ_beyond_rounding(const std::string& actual, const std::string& expected) {
  const auto a = csv_fields(actual), e = csv_fields(expected);
  if (a.size() != e.size()) return std::to_string(a.size()) + " lines against " + std::to_string(e.size());
  if (a.empty() || a[0] != e[0]) return "the columns differ";
  std::vector<double> scale(e[0].size(), 0.0);
  for (const auto& row : e)
    for (std::size_t c = 0; c < row.size() && c < scale.size(); ++c)
      if (double v = 0.0; csv_number(row[c], &v)) scale[c] = std::max(scale[c], std::abs(v));
  std::string out;
  for (std::size_t r = 1; r < e.size(); ++r) {
    if (a[r].size() != e[r].size()) {
      out += "row " + std::to_string(r) + ": a field count differs\n";
      continue;
    }
    for (std::size_t c = 0; c < e[r].size(); ++c) {
      if (a[r][c] == e[r][c]) continue;
      double va = 0.0, ve = 0.0;
      bool close = csv_number(a[r][c], &va) && csv_number(e[r][c], &ve);
      if (close) {
        const double big = std::max(std::abs(va), std::abs(ve));
        const double unit = std::pow(10.0, std::floor(std::log10(big)) - 5.0);
        close = std::abs(va - ve) <= unit * (1.0 + 1e-9) || std::abs(va - ve) <= 1e-6 * scale[c];
      }
      if (!close) out += "row " + std::to_string(r) + " " + e[0][c] + ": " + a[r][c] + " against " + e[r][c] + "\n";
    }
  }
  return out;
}

}  // namespace shakearray::testing
