#include "shakearray/core/record.hpp"

#include <algorithm>
#include <limits>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "shakearray/core/resources.hpp"
#include "shakearray/core/validate.hpp"

namespace shakearray {

AccelerationUnit parse_acceleration_unit(const std::string& t) {
  if (t == "g") return AccelerationUnit::kG;
  if (t == "m/s2" || t == "m/s^2") return AccelerationUnit::kMetrePerSecond2;
  if (t == "cm/s2" || t == "cm/s^2" || t == "gal") return AccelerationUnit::kCentimetrePerSecond2;
  throw std::invalid_argument("unknown acceleration unit '" + t + "' (known: g, m/s2, cm/s2)");
}

double to_metre_per_second2(AccelerationUnit u) noexcept {
  switch (u) {
    case AccelerationUnit::kG:
      return kStandardGravity;
    case AccelerationUnit::kMetrePerSecond2:
      return 1.0;
    case AccelerationUnit::kCentimetrePerSecond2:
      return 0.01;
  }
  return 1.0;
}

namespace {

struct Line {
  int number = 0;
  std::string text;
};

std::vector<Line> split_lines(std::string_view text) {
  std::vector<Line> lines;
  int n = 0;
  for (const std::string_view l : text_lines(text)) lines.push_back({++n, std::string(l)});
  if (!lines.empty() && lines.back().text.empty()) lines.pop_back();  // after the last line break
  return lines;
}

bool is_comment_or_blank(const std::string& s) {
  const auto i = s.find_first_not_of(" \t");
  return i == std::string::npos || s[i] == '#' || s[i] == '%' || s[i] == '!';
}

// A decimal comma ("5.96 1,5") would read as two values: refused where a line separates
// its values by blanks and a comma sits between two digits.
std::string decimal_comma(const std::string& s) {
  if (s.find_first_of(" \t") == std::string::npos) return "";
  std::string word;
  std::istringstream in(s);
  while (in >> word)
    for (std::size_t i = 1; i + 1 < word.size(); ++i)
      if (word[i] == ',' && std::isdigit(static_cast<unsigned char>(word[i - 1])) &&
          std::isdigit(static_cast<unsigned char>(word[i + 1])))
        return word;
  return "";
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == ' ' || c == '\t' || c == ',' || c == ';') {
      if (!cur.empty()) out.push_back(cur), cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

bool parse_double(const std::string& tok, double* v) { return parse_decimal(tok, v); }

[[noreturn]] void fail(const std::filesystem::path& p, int line, const std::string& what) {
  throw std::runtime_error("record " + p.string() + (line > 0 ? ":" + std::to_string(line) : "") + ": " + what);
}

double number_at(const std::filesystem::path& p, const Line& l, const std::string& tok) {
  double v = 0.0;
  if (!parse_double(tok, &v)) fail(p, l.number, "'" + check::printable(tok) + "' is not a number");
  if (!std::isfinite(v)) fail(p, l.number, "value '" + tok + "' is not finite");
  return v;
}

void refuse_decimal_comma(const std::filesystem::path& p, const Line& l) {
  const std::string w = decimal_comma(l.text);
  if (!w.empty())
    fail(p, l.number,
         "'" + w +
             "' looks like a decimal comma; values here are separated by blanks, and a comma "
             "would split it in two: write a decimal point");
}

const std::regex& npts_card() {
  static const std::regex r(R"(NPTS\s*=\s*(\d+)\s*,\s*DT\s*=\s*([0-9.Ee+-]+))", std::regex::icase);
  return r;
}

// The acceleration unit a header line states in words, "UNITS OF G", "The units are (g)",
// "Acc. in cm/sec^2", "acceleration in m/s/s": its factor to m/s^2, or 0 (with the word in
// *word when a unit is stated that is not one of these).
double stated_unit(const std::string& line, std::string* word) {
  std::string upper = line;
  std::transform(upper.begin(), upper.end(), upper.begin(), ::toupper);
  static const std::regex units(R"(UNITS?\s*(?:OF|ARE|IN|IS|:|=)\s*\(?\s*([A-Z0-9/^*\-]+))");
  static const std::regex acc_in(R"(\bACC(?:EL(?:ERATION)?)?\.?\s+(?:IS\s+)?IN\s+\(?\s*([A-Z0-9/^*\-]+))");
  std::smatch u;
  if (!std::regex_search(upper, u, units) && !std::regex_search(upper, u, acc_in)) return 0.0;
  const std::string w = u[1].str();
  word->clear();
  if (w == "G" || w == "GS") return kStandardGravity;
  if (w == "GAL" || w == "GALS" || w == "CM/S2" || w == "CM/S^2" || w == "CM/SEC2" || w == "CM/S/S" || w == "CM/SEC/SEC" ||
      w == "CM/SEC^2")
    return 0.01;
  if (w == "M/S2" || w == "M/S^2" || w == "M/SEC2" || w == "M/S/S" || w == "M/SEC/SEC" || w == "M/SEC^2") return 1.0;
  *word = w;
  return 0.0;
}

// The unit that the comment lines state, or 0.
double unit_from_comments(const std::vector<Line>& lines, int* line) {
  for (const Line& l : lines) {
    if (!is_comment_or_blank(l.text)) continue;
    std::string word;
    if (const double f = stated_unit(l.text, &word); f > 0.0) {
      *line = l.number;
      return f;
    }
  }
  return 0.0;
}

GroundMotion read_at2(const RecordSpec& spec, const std::vector<Line>& lines, double* unit_from_file, int* unit_line) {
  GroundMotion g;
  g.format = "at2";
  std::size_t card = lines.size();
  std::smatch m;
  for (std::size_t i = 0; i < std::min<std::size_t>(lines.size(), 10); ++i) {
    if (std::regex_search(lines[i].text, m, npts_card())) {
      card = i;
      break;
    }
    std::string word;
    if (const double f = stated_unit(lines[i].text, &word); f > 0.0) {
      *unit_from_file = f;
      *unit_line = lines[i].number;
    } else if (!word.empty()) {
      fail(spec.path, lines[i].number,
           "the header states the unit '" + word + "', which ShakeArray does not read (g, gal or cm/s2, m/s2): give simulate.record_unit");
    }
  }
  if (card == lines.size()) fail(spec.path, 0, "no 'NPTS= n, DT= dt' card in the first 10 lines of an AT2 file");
  const long npts = std::stol(m[1].str());
  g.dt_s = std::stod(m[2].str());
  if (!(g.dt_s > 0.0)) fail(spec.path, lines[card].number, "DT must be > 0");
  if (card >= 1) g.source = spec.path.string() + " (" + lines[1].text + ")";
  for (std::size_t i = card + 1; i < lines.size(); ++i) {
    refuse_decimal_comma(spec.path, lines[i]);
    for (const std::string& tok : split(lines[i].text))
      g.acceleration_m_s2.push_back(number_at(spec.path, lines[i], tok));
  }
  if (static_cast<long>(g.acceleration_m_s2.size()) != npts)
    fail(spec.path, 0,
         "truncated or overlong AT2: NPTS = " + std::to_string(npts) + " but " +
             std::to_string(g.acceleration_m_s2.size()) + " values");
  return g;
}

double dt_from_comments(const std::vector<Line>& lines) {
  static const std::regex r(R"(dt\s*=\s*([0-9.Ee+-]+))", std::regex::icase);
  std::smatch m;
  for (const Line& l : lines)
    if (is_comment_or_blank(l.text) && std::regex_search(l.text, m, r)) return std::stod(m[1].str());
  return 0.0;
}

void check_uniform(const RecordSpec& spec, const std::vector<double>& t, const std::vector<int>& line_no, double* dt) {
  if (t.size() < 2) fail(spec.path, 0, "fewer than two samples");
  *dt = (t.back() - t.front()) / static_cast<double>(t.size() - 1);
  if (!(*dt > 0.0)) fail(spec.path, 0, "time does not increase");
  for (std::size_t i = 1; i < t.size(); ++i) {
    const double step = t[i] - t[i - 1];
    if (std::abs(step - *dt) > 1e-3 * *dt)
      fail(
          spec.path, line_no[i],
          "non-uniform time step: " + std::to_string(step) + " s where the mean step is " + std::to_string(*dt) + " s");
  }
}

int column_index(const RecordSpec& spec, const std::vector<std::string>& header) {
  if (spec.column.empty()) return -1;
  int idx = 0;
  const auto [ptr, ec] = std::from_chars(spec.column.data(), spec.column.data() + spec.column.size(), idx);
  if (ec == std::errc() && ptr == spec.column.data() + spec.column.size()) return idx - 1;
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == spec.column) return static_cast<int>(i);
  fail(spec.path, 0, "no column '" + spec.column + "'");
}

}  // namespace

GroundMotion load_record(const RecordSpec& spec) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(spec.path, ec))
    throw std::runtime_error("record '" + spec.path.string() + "' does not exist or is not a file" +
                             data_search_text(spec.path));
  const auto size = std::filesystem::file_size(spec.path, ec);
  if (ec || size > kMaxRecordBytes)
    throw std::runtime_error("record '" + spec.path.string() + "' is larger than " +
                             std::to_string(kMaxRecordBytes >> 20) + " MiB");
  std::ifstream f(spec.path, std::ios::binary);
  if (!f) throw std::runtime_error("record '" + spec.path.string() + "' cannot be opened");
  std::ostringstream text;
  text << f.rdbuf();
  return parse_record(spec, text.str());
}

GroundMotion parse_record(const RecordSpec& spec, std::string_view text) {
  const std::vector<Line> lines = split_lines(text);

  std::string format = spec.format;
  std::vector<const Line*> data;
  for (const Line& l : lines)
    if (!is_comment_or_blank(l.text)) data.push_back(&l);
  if (format == "auto") {
    bool card = false;
    for (std::size_t i = 0; i < std::min<std::size_t>(lines.size(), 10) && !card; ++i)
      card = std::regex_search(lines[i].text, npts_card());
    if (!card)  // an AT2 header whose NPTS card does not read (missing, negative, garbled)
      for (std::size_t i = 0; i < std::min<std::size_t>(lines.size(), 10); ++i) {
        std::string upper = lines[i].text;
        std::transform(upper.begin(), upper.end(), upper.begin(), ::toupper);
        if (upper.find("NPTS") != std::string::npos)
          fail(spec.path, lines[i].number,
               "an AT2 header, but its card does not read as 'NPTS= n, DT= dt' with n and dt > 0: '" + lines[i].text +
                   "'");
      }
    if (card) {
      format = "at2";
    } else if (data.empty()) {
      fail(spec.path, 0, "no data");
    } else {
      const auto first = split(data.front()->text);
      double v = 0.0;
      const bool numeric = !first.empty() && std::all_of(first.begin(), first.end(),
                                                         [&](const std::string& t) { return parse_double(t, &v); });
      if (!numeric) {
        format = "csv";
      } else if (first.size() == 2 && data.size() >= 2) {
        double t0 = 0.0, t1 = 0.0;
        const auto second = split(data[1]->text);
        const bool no_step = spec.dt_s == 0.0 && dt_from_comments(lines) == 0.0;
        format =
            (second.size() == 2 && parse_double(first[0], &t0) && parse_double(second[0], &t1) && t1 > t0 && no_step)
                ? "time_value"
                : "columns";
        // Two columns, no step given: the first can only be time, so one that does not
        // rise is named where it stops rising.
        if (format == "columns" && no_step && second.size() == 2 && parse_double(second[0], &t1))
          fail(spec.path, data[1]->number,
               "the first column does not rise from line " + std::to_string(data[0]->number) +
                   " as a time column must, and the file gives no dt: fix the time column, or give "
                   "simulate.record_dt_s (and simulate.record_format = \"columns\")");
      } else {
        format = "columns";
      }
    }
  }

  double unit_factor = 0.0;  // 0 = not known yet
  if (!spec.unit.empty()) unit_factor = to_metre_per_second2(parse_acceleration_unit(spec.unit));
  GroundMotion g;
  double file_unit = 0.0;
  int file_unit_line = 0;
  if (format == "at2") {
    g = read_at2(spec, lines, &file_unit, &file_unit_line);
  } else if (format == "time_value" || format == "columns" || format == "csv") {
    g.format = format;
    std::size_t first_data = 0;
    std::vector<std::string> header;
    int col = -1, tcol = -1;
    if (format == "csv") {
      if (data.empty()) fail(spec.path, 0, "no header row");
      header = split(data.front()->text);
      first_data = 1;
      col = column_index(spec, header);
      for (std::size_t i = 0; i < header.size(); ++i)
        if (header[i] == "t" || header[i] == "time" || header[i] == "t_s") tcol = static_cast<int>(i);
      if (col < 0) col = tcol == 0 ? 1 : 0;
    } else if (format == "time_value") {
      tcol = 0;
      col = 1;
    } else {
      col = std::max(0, column_index(spec, {}));
    }
    std::vector<double> t;
    std::vector<int> line_no;
    for (std::size_t i = first_data; i < data.size(); ++i) {
      refuse_decimal_comma(spec.path, *data[i]);
      const auto tok = split(data[i]->text);
      const int need = std::max(col, tcol) + 1;
      if (static_cast<int>(tok.size()) < need)
        fail(spec.path, data[i]->number,
             "row has " + std::to_string(tok.size()) + " value(s), expected at least " + std::to_string(need));
      g.acceleration_m_s2.push_back(number_at(spec.path, *data[i], tok[static_cast<std::size_t>(col)]));
      if (tcol >= 0) t.push_back(number_at(spec.path, *data[i], tok[static_cast<std::size_t>(tcol)]));
      line_no.push_back(data[i]->number);
    }
    if (spec.dt_s > 0.0) {
      g.dt_s = spec.dt_s;
    } else if (tcol >= 0) {
      check_uniform(spec, t, line_no, &g.dt_s);
    } else {
      g.dt_s = dt_from_comments(lines);
      if (!(g.dt_s > 0.0)) fail(spec.path, 0, "no time column and no dt in the file: give simulate.record_dt_s");
    }
    g.source = spec.path.string();
    file_unit = unit_from_comments(lines, &file_unit_line);  // "% Acc. in cm/sec^2 and dt=0.005 sec."
  } else {
    throw std::runtime_error("record format '" + format + "' is not one of auto, at2, time_value, csv, columns");
  }
  if (file_unit != 0.0) {
    if (unit_factor != 0.0 && unit_factor != file_unit && spec.unit_from_user)
      fail(spec.path, file_unit_line,
           "the header's unit disagrees with simulate.record_unit = \"" + spec.unit +
               "\": remove simulate.record_unit, or correct it");
    unit_factor = file_unit;  // what the file says of itself
  }
  if (unit_factor == 0.0)
    fail(spec.path, 0, "the file does not state its unit: give simulate.record_unit (g, m/s2 or cm/s2)");
  if (g.acceleration_m_s2.size() < 2) fail(spec.path, 0, "fewer than two samples");
  for (double& a : g.acceleration_m_s2) a *= unit_factor;
  return g;
}

const char* decimal_prefix(const char* begin, const char* end, double* value) {
  const char* p = begin;
  while (p < end && (*p == ' ' || *p == '\t')) ++p;
  const char* digits = p < end && *p == '+' ? p + 1 : p;  // from_chars takes '-' but not '+'
  if (digits < end && digits[0] == '0' && digits + 1 < end && (digits[1] == 'x' || digits[1] == 'X')) return begin;
  if (digits < end && digits[0] == '-' && digits + 2 < end && digits[1] == '0' && (digits[2] == 'x' || digits[2] == 'X'))
    return begin;
  double v = 0.0;
  const auto [q, ec] = std::from_chars(digits, end, v, std::chars_format::general);
  if (ec == std::errc::result_out_of_range) {
    // A value beyond a double's range: taken as infinite (refused later, naming the sample).
    *value = (*digits == '-' ? -1.0 : 1.0) * std::numeric_limits<double>::infinity();
    return q;
  }
  if (ec != std::errc() || (digits != p && *digits == '-')) return begin;
  *value = v;
  return q;
}

bool parse_decimal(std::string_view text, double* value) {
  const char* b = text.data();
  const char* e = b + text.size();
  while (e > b && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r')) --e;
  double v = 0.0;
  const char* q = decimal_prefix(b, e, &v);
  if (q == b || q != e) return false;
  *value = v;
  return true;
}

std::vector<std::string_view> text_lines(std::string_view text) {
  if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);
  std::vector<std::string_view> lines;
  std::size_t start = 0;
  while (true) {
    const std::size_t k = text.find_first_of("\r\n", start);
    if (k == std::string_view::npos) {
      lines.push_back(text.substr(start));
      return lines;
    }
    lines.push_back(text.substr(start, k - start));
    start = k + ((text[k] == '\r' && k + 1 < text.size() && text[k + 1] == '\n') ? 2 : 1);
  }
}

void check_file_size(const std::filesystem::path& path, std::uintmax_t max_bytes, const std::string& what) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw std::runtime_error(what + " '" + path.string() + "' does not exist or is not a file");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw std::runtime_error(what + " '" + path.string() + "' cannot be read");
  if (size > max_bytes)
    throw std::runtime_error(what + " '" + path.string() + "' is " + std::to_string(size >> 20) + " MiB, larger than the " +
                             std::to_string(max_bytes >> 20) + " MiB read here");
}

}  // namespace shakearray
