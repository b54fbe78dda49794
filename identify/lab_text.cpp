// The text readers of lab records (lab_data.hpp): CSV, the header-block exports of MTS
// (DAQ, 793, TestSuite) and others, and LabVIEW LVM.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <optional>
#include <sstream>

#include "lab_columns.hpp"
#include "shakearray/core/record.hpp"
#include "shakearray/core/validate.hpp"

namespace shakearray::identify::detail {

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string trim(std::string_view s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  std::string t(s.substr(a, b - a));
  if (t.size() >= 2 && t.front() == '"' && t.back() == '"') t = t.substr(1, t.size() - 2);
  return t;
}

bool parse_double(std::string_view s, double* v) {
  const std::string t = trim(s);
  if (t.empty()) return false;
  return parse_decimal(t, v);
}

std::string fmt(double v) {
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}

std::string sample_at(std::size_t i, const Columns& c) {
  if (i < c.line_of.size()) return "sample " + std::to_string(i + 1) + " (line " + std::to_string(c.line_of[i]) + ")";
  return c.first_data_line ? "sample " + std::to_string(i + 1) + " (line " + std::to_string(c.first_data_line + i) + ")"
                           : "sample " + std::to_string(i + 1);
}

double seconds_per(std::string_view unit) {
  const std::string u = lower(trim(unit));
  if (u == "s" || u == "sec" || u == "secs" || u == "second" || u == "seconds") return 1.0;
  if (u == "ms" || u == "msec" || u == "millisecond" || u == "milliseconds") return 1e-3;
  if (u == "us" || u == "usec" || u == "microsecond" || u == "microseconds") return 1e-6;
  if (u == "min" || u == "minute" || u == "minutes") return 60.0;
  return 0.0;
}

namespace {

bool is_unit_text(const std::string& u) {
  if (u.empty()) return true;
  if (seconds_per(u) > 0.0) return true;
  try {
    (void)parse_unit(u);
    return true;
  } catch (const LabDataError&) {
    return false;
  }
}

}  // namespace

std::pair<std::string, std::string> name_and_unit(const std::string& name) {
  const std::string t = trim(name);
  for (const auto& [open, close] : {std::pair{'(', ')'}, std::pair{'[', ']'}, std::pair{'{', '}'}}) {
    if (t.size() < 3 || t.back() != close) continue;
    const std::size_t at = t.rfind(open);
    if (at == std::string::npos || at == 0) continue;
    const std::string unit = trim(std::string_view(t).substr(at + 1, t.size() - at - 2));
    if (!unit.empty() && is_unit_text(unit)) return {trim(std::string_view(t).substr(0, at)), unit};
  }
  return {t, ""};
}

namespace {

std::vector<std::string> split(std::string_view line, char delim) {
  std::vector<std::string> out;
  if (delim == ' ') {
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
      if (i >= line.size()) break;
      std::size_t j = i;
      while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
      out.emplace_back(line.substr(i, j - i));
      i = j;
    }
    return out;
  }
  // RFC 4180 quoting: a field in double quotes may hold the delimiter, and "" is a quote.
  std::size_t i = 0;
  for (;;) {
    std::size_t j = i;
    while (j < line.size() && (line[j] == ' ' || line[j] == '\t') && line[j] != delim) ++j;
    if (j < line.size() && line[j] == '"') {
      std::string field;
      std::size_t k = j + 1;
      for (; k < line.size(); ++k) {
        if (line[k] != '"') {
          field += line[k];
        } else if (k + 1 < line.size() && line[k + 1] == '"') {
          field += '"';
          ++k;
        } else {
          break;
        }
      }
      const std::size_t next = line.find(delim, k);
      out.push_back(field);
      if (next == std::string_view::npos) break;
      i = next + 1;
      continue;
    }
    const std::size_t k = line.find(delim, i);
    out.push_back(trim(line.substr(i, k == std::string_view::npos ? std::string_view::npos : k - i)));
    if (k == std::string_view::npos) break;
    i = k + 1;
  }
  return out;
}

bool blank_or_comment(std::string_view l) {
  const std::string t = trim(l);
  return t.empty() || t[0] == '#' || t[0] == '%' || t[0] == '!';
}

bool is_number(const std::string& f) {
  double v = 0.0;
  return parse_double(f, &v);
}

bool all_numeric(const std::vector<std::string>& fields) {
  return !fields.empty() && std::all_of(fields.begin(), fields.end(), is_number);
}

char delimiter_of(std::string_view line) {
  for (char d : {'\t', ',', ';'})
    if (line.find(d) != std::string_view::npos) return d;
  return ' ';
}

// A units line: at least half its fields are units (one that does not parse is kept as
// given, and refused by name when its channel is read, not taken for a names line).
bool looks_like_units(const std::vector<std::string>& fields) {
  return 2 * static_cast<std::size_t>(std::count_if(fields.begin(), fields.end(), is_unit_text)) >= fields.size();
}

// ---- date-times -------------------------------------------------------------------------

// Days from 0001-01-01 to a date of the proleptic Gregorian calendar: the whole years
// before it with their leap days, the months before it, the day.
std::int64_t day_number(std::int64_t y, unsigned m, unsigned d) {
  static constexpr unsigned kBefore[12] = {0, 31, 59, 90, 120, 151, 181, 212, 243, 273, 304, 334};
  const std::int64_t p = y - 1;
  const bool leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
  return 365 * p + p / 4 - p / 100 + p / 400 + kBefore[m - 1] + (leap && m > 2 ? 1 : 0) + (d - 1);
}

// Reads digits [at, at + max) as a whole number, at least one.
bool digits(std::string_view s, std::size_t* at, std::size_t max, unsigned* v) {
  std::size_t k = 0;
  *v = 0;
  while (*at < s.size() && k < max && std::isdigit(static_cast<unsigned char>(s[*at]))) {
    *v = *v * 10 + static_cast<unsigned>(s[*at] - '0');
    ++*at;
    ++k;
  }
  return k > 0;
}

/// A date-time as whole days since 0001-01-01 and seconds into its day (apart, for seconds
/// since year 1 in one double would keep only 8 microseconds), of a date-time as DAQ software writes it: "MM/DD/YYYY hh:mm:ss[.fff]
/// [AM|PM]", "YYYY-MM-DD[ T]hh:mm:ss[.fff]", "YYYY/MM/DD hh:mm:ss[.fff]", or a time of day
/// alone "hh:mm:ss[.fff] [AM|PM]"; nullopt if the text is none of them.
std::optional<std::pair<std::int64_t, double>> parse_datetime(std::string_view text) {
  const std::string t = trim(text);
  std::string_view s(t);
  std::size_t at = 0;
  unsigned a = 0, b = 0, c = 0;
  std::int64_t days = 0;
  // A date first, if a separator follows the first number.
  {
    std::size_t p = 0;
    unsigned first = 0;
    if (digits(s, &p, 4, &first) && p < s.size() && (s[p] == '/' || s[p] == '-')) {
      const char sep = s[p];
      const std::size_t width = p;
      ++p;
      if (!digits(s, &p, 2, &b) || p >= s.size() || s[p] != sep) return std::nullopt;
      ++p;
      if (!digits(s, &p, 4, &c)) return std::nullopt;
      unsigned y = 0, m = 0, d = 0;
      if (width == 4) {
        y = first, m = b, d = c;  // YYYY-MM-DD or YYYY/MM/DD
      } else {
        m = first, d = b, y = c;  // MM/DD/YYYY (US, as MTS writes it)
      }
      if (m < 1 || m > 12 || d < 1 || d > 31 || y < 1900 || y > 9999) return std::nullopt;
      days = day_number(y, m, d);
      at = p;
      while (at < s.size() && (s[at] == ' ' || s[at] == 'T')) ++at;
    }
  }
  if (!digits(s, &at, 2, &a) || at >= s.size() || s[at] != ':') return std::nullopt;
  ++at;
  if (!digits(s, &at, 2, &b) || at >= s.size() || s[at] != ':') return std::nullopt;
  ++at;
  if (!digits(s, &at, 2, &c)) return std::nullopt;
  double frac = 0.0;
  if (at < s.size() && s[at] == '.') {
    ++at;
    double scale = 0.1;
    std::size_t k = 0;
    while (at < s.size() && std::isdigit(static_cast<unsigned char>(s[at]))) {
      frac += scale * (s[at] - '0');
      scale *= 0.1;
      ++at;
      ++k;
    }
    if (k == 0) return std::nullopt;
  }
  while (at < s.size() && s[at] == ' ') ++at;
  unsigned hour = a;
  const std::string rest = lower(s.substr(at));
  if (rest == "am" || rest == "pm") {
    if (hour < 1 || hour > 12) return std::nullopt;
    hour = hour % 12 + (rest == "pm" ? 12 : 0);
  } else if (!rest.empty()) {
    return std::nullopt;
  }
  if (hour > 23 || b > 59 || c > 60) return std::nullopt;
  return std::pair{days, hour * 3600.0 + b * 60.0 + c + frac};
}

// ---- the header block -------------------------------------------------------------------

// "Key: value", "Key = value", "Key<TAB>value" or a CSV "Key","value": the key and value.
std::optional<std::pair<std::string, std::string>> key_value(std::string_view line) {
  const std::vector<std::string> f = split(line, delimiter_of(line) == ' ' ? '\t' : delimiter_of(line));
  if (f.size() >= 2 && !f[0].empty() && !is_number(f[0])) {
    std::string v;
    for (std::size_t i = 1; i < f.size(); ++i)
      if (!f[i].empty()) v += (v.empty() ? "" : " ") + f[i];
    std::string k = f[0];
    if (!k.empty() && (k.back() == ':' || k.back() == '=')) k.pop_back();
    return std::pair{trim(k), v};
  }
  const std::string t = trim(line);
  const std::size_t at = t.find_first_of(":=");
  if (at == std::string::npos || at == 0) return std::nullopt;
  return std::pair{trim(std::string_view(t).substr(0, at)), trim(std::string_view(t).substr(at + 1))};
}

// The number that starts `text`, and the word after it ("0.001 s", "1000 Hz").
bool number_and_word(const std::string& text, double* v, std::string* word) {
  const char* b = text.data();
  const char* e = decimal_prefix(b, b + text.size(), v);
  if (e == b) return false;
  *word = lower(trim(std::string_view(e, static_cast<std::size_t>(b + text.size() - e))));
  return true;
}

// The header's sampling interval, rate and sample count, in the words exports use.
void header_facts(const std::string& file, Columns* c) {
  double dt = 0.0, rate = 0.0;
  std::string dt_key, rate_key;
  for (const auto& [key, value] : c->header) {
    const auto [k, key_unit] = name_and_unit(key);
    const std::string lk = lower(k);
    double v = 0.0;
    std::string word;
    if (!number_and_word(value, &v, &word)) continue;
    if (word.empty()) word = lower(key_unit);
    if (lk == "sampling interval" || lk == "sample interval" || lk == "delta_x" || lk == "delta t" || lk == "dt" ||
        lk == "time step" || lk == "sampling period" || lk == "sample period" || lk == "time interval") {
      const double unit = word.empty() ? 1.0 : seconds_per(word);
      if (unit > 0.0 && v > 0.0 && dt == 0.0) {
        dt = v * unit;
        dt_key = key;
      }
    } else if (lk == "sampling rate" || lk == "sample rate" || lk == "sampling frequency" || lk == "scan rate" ||
               lk == "sample frequency" || lk == "rate") {
      const double unit = word.empty() || word == "hz" || word == "samples/s" || word == "sps" || word == "s/s" ? 1.0
                          : word == "khz"                                                                 ? 1e3
                                                                                                          : 0.0;
      if (unit > 0.0 && v > 0.0 && rate == 0.0) {
        rate = v * unit;
        rate_key = key;
      }
    } else if (lk == "sample count" || lk == "samples" || lk == "number of samples" || lk == "npts" ||
               lk == "points" || lk == "number of points") {
      if (v >= 1.0 && v == std::floor(v) && v < 1e15 && c->header_count == 0) c->header_count = static_cast<std::size_t>(v);
    }
  }
  if (dt > 0.0 && rate > 0.0 && std::abs(dt * rate - 1.0) > 1e-6)
    throw LabDataError(file + ": the header's " + dt_key + " (" + fmt(dt) + " s) and " + rate_key + " (" + fmt(rate) +
                       " Hz) disagree");
  if (dt > 0.0) {
    c->header_dt_s = dt;
    c->header_dt_key = dt_key;
  } else if (rate > 0.0) {
    c->header_dt_s = 1.0 / rate;
    c->header_dt_key = rate_key;
  }
}

// ---- the table --------------------------------------------------------------------------

// Which fields are numbers, for telling data rows from the header's.
std::vector<bool> numeric_pattern(const std::vector<std::string>& f) {
  std::vector<bool> p(f.size());
  for (std::size_t i = 0; i < f.size(); ++i) p[i] = is_number(f[i]);
  return p;
}

// Rows alike: the same numeric fields over their common width, and the longer one's extra
// fields not numbers (a trailing events column, empty on most rows).
bool alike(const std::vector<bool>& a, const std::vector<bool>& b) {
  const std::size_t n = std::min(a.size(), b.size());
  for (std::size_t i = 0; i < n; ++i)
    if (a[i] != b[i]) return false;
  const std::vector<bool>& longer = a.size() > b.size() ? a : b;
  for (std::size_t i = n; i < longer.size(); ++i)
    if (longer[i]) return false;
  return true;
}

// A data row: numbers in at least half its fields, at least one. The first of the data is
// a data row followed by up to four alike (so that "Key  0.001" lines of a header are not).
std::size_t find_data(const std::vector<std::string_view>& lines, std::size_t from, char* delim) {
  for (std::size_t i = from; i < lines.size(); ++i) {
    if (blank_or_comment(lines[i])) continue;
    const char d = delimiter_of(lines[i]);
    const std::vector<std::string> f = split(lines[i], d);
    const std::vector<bool> p = numeric_pattern(f);
    const auto numbers = static_cast<std::size_t>(std::count(p.begin(), p.end(), true));
    if (numbers == 0 || 2 * numbers < f.size()) continue;
    bool ok = true;
    int seen = 0;
    for (std::size_t k = i + 1; k < lines.size() && seen < 4; ++k) {
      if (blank_or_comment(lines[k])) continue;
      ++seen;
      if (!alike(p, numeric_pattern(split(lines[k], d)))) {
        ok = false;
        break;
      }
    }
    if (ok) {
      *delim = d;
      return i;
    }
  }
  return lines.size();
}

// The rows from `from` on into c (names set): numbers in the number columns, text columns
// (events, comments) kept as names only, a date-time column read as seconds from its first
// row. A row may leave off trailing text fields.
void read_table(const std::vector<std::string_view>& lines, std::size_t from, char delim, const std::string& file,
                Columns* c, std::size_t stop = std::string::npos) {
  const std::size_t width = c->names.size();
  const std::size_t end = std::min(stop, lines.size());
  // Each column's kind from its first non-empty field.
  enum class Kind { kUnknown, kNumber, kDateTime, kText };
  std::vector<Kind> kind(width, Kind::kUnknown);
  std::size_t undecided = width;
  for (std::size_t i = from; i < end && undecided > 0; ++i) {
    if (blank_or_comment(lines[i])) continue;
    const std::vector<std::string> f = split(lines[i], delim);
    for (std::size_t j = 0; j < std::min(width, f.size()); ++j) {
      if (kind[j] != Kind::kUnknown || trim(f[j]).empty()) continue;
      const std::string t = lower(trim(f[j]));
      // Text holds a letter ("DAQ Start"); a field without one that is not a number is a
      // damaged number, refused as such below.
      const bool letters = std::any_of(t.begin(), t.end(), [](char ch) { return std::isalpha(static_cast<unsigned char>(ch)); });
      kind[j] = is_number(f[j]) || t == "nan" || t == "-nan" ? Kind::kNumber
                : parse_datetime(f[j])                      ? Kind::kDateTime
                : letters                                   ? Kind::kText
                                                            : Kind::kNumber;
      --undecided;
    }
  }
  std::vector<double> first_time(width, std::nan(""));
  std::vector<std::int64_t> first_day(width, 0);
  c->values.assign(width, {});
  c->text.assign(width, false);
  for (std::size_t j = 0; j < width; ++j) c->text[j] = kind[j] == Kind::kText || kind[j] == Kind::kUnknown;
  for (std::size_t i = from; i < end; ++i) {
    if (blank_or_comment(lines[i])) continue;
    std::vector<std::string> f = split(lines[i], delim);
    if (f.size() > width)
      throw LabDataError(file + ":" + std::to_string(i + 1) + ": " + std::to_string(f.size()) + " fields where the header has " +
                         std::to_string(width));
    if (f.size() < width) {
      for (std::size_t j = f.size(); j < width; ++j)
        if (!c->text[j])
          throw LabDataError(file + ":" + std::to_string(i + 1) + ": " + std::to_string(f.size()) +
                             " fields where the header has " + std::to_string(width));
      f.resize(width);
    }
    for (std::size_t j = 0; j < width; ++j) {
      if (c->text[j]) continue;
      double v = 0.0;
      if (kind[j] == Kind::kDateTime) {
        const auto s = parse_datetime(f[j]);
        if (!s)
          throw LabDataError(file + ":" + std::to_string(i + 1) + ": column '" + check::printable(c->names[j]) + "': '" +
                             check::printable(f[j]) + "' is not a date-time as the column's first is");
        if (std::isnan(first_time[j])) {
          first_day[j] = s->first;
          first_time[j] = s->second;
        }
        v = static_cast<double>(s->first - first_day[j]) * 86400.0 + (s->second - first_time[j]);
      } else if (!parse_double(f[j], &v)) {
        const std::string t = lower(trim(f[j]));
        if (t == "nan" || t == "-nan")
          v = std::nan("");
        else
          throw LabDataError(file + ":" + std::to_string(i + 1) + ": column '" + check::printable(c->names[j]) + "': '" +
                             check::printable(f[j]) + "' is not a number");
      }
      c->values[j].push_back(v);
    }
    c->line_of.push_back(i + 1);
  }
  for (std::size_t j = 0; j < width; ++j)
    if (kind[j] == Kind::kDateTime) {
      c->units[j] = "s";
      c->notes.push_back("column '" + c->names[j] + "' is a date-time, read as seconds from its first row");
    }
}

// Units written in the names ("Force (kN)") where no units line gives them.
void units_from_names(Columns* c) {
  for (std::size_t j = 0; j < c->names.size(); ++j) {
    auto [name, unit] = name_and_unit(c->names[j]);
    if (!unit.empty() && c->units[j].empty()) c->units[j] = unit;
  }
}

}  // namespace

Columns parse_csv(std::string_view text, const std::string& file) {
  const auto lines = text_lines(text);
  std::size_t h = 0;
  while (h < lines.size() && blank_or_comment(lines[h])) ++h;
  if (h == lines.size()) throw LabDataError(file + ": no header row (a CSV record needs one naming its columns)");
  char delim = delimiter_of(lines[h]);
  if (delim == ' ') delim = ',';
  Columns c;
  // The names are the first row, unless it is narrower than the data: then the rows above
  // the names are a header block ("Key","value" lines, as TestSuite writes), and the names
  // are the row above the data (or above its units row).
  std::size_t names_at = h;
  char data_delim = delim;
  const std::size_t d = find_data(lines, h, &data_delim);
  if (d < lines.size() && d > h && split(lines[h], delim).size() < split(lines[d], data_delim).size()) {
    std::vector<std::size_t> above;
    for (std::size_t i = d; i-- > h && above.size() < 2;)
      if (!blank_or_comment(lines[i])) above.push_back(i);
    names_at = above[0];
    if (above.size() > 1 && looks_like_units(split(lines[above[0]], data_delim)) &&
        !looks_like_units(split(lines[above[1]], data_delim)))
      names_at = above[1];
    delim = data_delim;
    for (std::size_t i = h; i < names_at; ++i)
      if (!blank_or_comment(lines[i]))
        if (auto kv = key_value(lines[i])) c.header.push_back(*kv);
  }
  c.names = split(lines[names_at], delim);
  if (all_numeric(c.names))
    throw LabDataError(file + ":" + std::to_string(names_at + 1) + ": the first row is numbers, not a header naming the columns");
  c.units.assign(c.names.size(), "");
  // An optional units row under the header (as MTS exports have).
  std::size_t u = names_at + 1;
  while (u < lines.size() && blank_or_comment(lines[u])) ++u;
  std::size_t last_header = names_at;
  if (u < lines.size()) {
    const std::vector<std::string> f = split(lines[u], delim);
    if (f.size() == c.names.size() && !all_numeric(f) && looks_like_units(f)) {
      c.units = f;
      last_header = u;
    }
  }
  units_from_names(&c);
  c.first_data_line = last_header + 2;
  header_facts(file, &c);
  read_table(lines, last_header + 1, delim, file, &c);
  return c;
}

Columns parse_export(std::string_view text, const std::string& file) {
  const auto lines = text_lines(text);
  char delim = ' ';
  const std::size_t d = find_data(lines, 0, &delim);
  if (d == lines.size())
    throw LabDataError(file + ": no rows of numbers (a text export has a header, a line of names, then rows of data)");
  const std::size_t width = split(lines[d], delim).size();
  // The lines above the data: the nearest is units or names; names are the line above units.
  std::vector<std::size_t> above;
  for (std::size_t i = d; i-- > 0 && above.size() < 2;)
    if (!blank_or_comment(lines[i])) above.push_back(i);
  auto fields_of = [&](std::size_t i) { return split(lines[i], lines[i].find('\t') != std::string_view::npos ? '\t' : delim); };
  Columns c;
  std::size_t header_end = d;  // the header block is above this line
  if (!above.empty()) {
    const std::vector<std::string> f0 = fields_of(above[0]);
    const bool units_line = f0.size() >= width && !all_numeric(f0) && looks_like_units(f0);
    if (units_line && above.size() > 1 && fields_of(above[1]).size() >= width &&
        fields_of(above[1]).size() == f0.size() && !looks_like_units(fields_of(above[1]))) {
      c.units = f0;
      c.names = fields_of(above[1]);
      header_end = above[1];
    } else if (f0.size() >= width && !key_value(lines[above[0]]).has_value()) {
      c.names = f0;
      header_end = above[0];
    } else if (f0.size() >= width && f0.size() > 1) {
      c.names = f0;  // a names line with a ':' in a name
      header_end = above[0];
    }
  }
  if (c.names.empty())
    for (std::size_t j = 0; j < width; ++j) c.names.push_back(std::to_string(j + 1));
  c.units.resize(c.names.size());
  for (std::size_t i = 0; i < header_end; ++i)
    if (!blank_or_comment(lines[i]))
      if (auto kv = key_value(lines[i])) c.header.push_back(*kv);
  units_from_names(&c);
  header_facts(file, &c);
  c.first_data_line = d + 1;
  read_table(lines, d, delim, file, &c);
  return c;
}

// LabVIEW LVM: "LabVIEW Measurement", a file header to ***End_of_Header***, then one or more
// segments, each a header (Channels, Samples, Y_Unit_Label, X_Dimension, X0, Delta_X...)
// to ***End_of_Header***, a names line starting X_Value, and rows. Tab-separated unless
// the header says Separator Comma; the decimal separator must be a point.
Columns parse_lvm(std::string_view text, const std::string& file) {
  const auto lines = text_lines(text);
  std::size_t i = 0;
  while (i < lines.size() && trim(lines[i]).empty()) ++i;
  if (i == lines.size() || lower(trim(lines[i])).rfind("labview measurement", 0) != 0)
    throw LabDataError(file + ": not an LVM file (its first line is not 'LabVIEW Measurement')");
  auto is_end = [&](std::size_t k) { return lower(trim(lines[k])).rfind("***end_of_header***", 0) == 0; };
  char delim = '\t';
  bool x_none = false;
  std::vector<std::pair<std::string, std::string>> file_header;
  for (++i; i < lines.size() && !is_end(i); ++i) {
    const std::vector<std::string> f = split(lines[i], '\t');
    if (f.empty() || f[0].empty()) continue;
    const std::string key = lower(f[0]), value = f.size() > 1 ? trim(f[1]) : "";
    file_header.emplace_back(f[0], value);
    if (key == "separator") delim = lower(value) == "comma" ? ',' : '\t';
    if (key == "decimal_separator" && value != ".")
      throw LabDataError(file + ":" + std::to_string(i + 1) + ": the decimal separator is '" + check::printable(value) +
                         "': ShakeArray reads LVM files written with a point");
    if (key == "x_columns") x_none = lower(value) == "no";
  }
  if (i == lines.size()) throw LabDataError(file + ": the LVM file header has no ***End_of_Header***");
  ++i;
  Columns c;
  c.header = file_header;
  int segment = 0;
  double last_time = std::nan(""), dt = 0.0;
  while (i < lines.size()) {
    while (i < lines.size() && trim(lines[i]).empty()) ++i;
    if (i == lines.size()) break;
    ++segment;
    // The segment's header.
    std::vector<std::string> units;
    double seg_dt = 0.0, x0 = 0.0;
    for (; i < lines.size() && !is_end(i); ++i) {
      const std::vector<std::string> f = split(lines[i], delim);
      if (f.empty()) continue;
      const std::string key = lower(f[0]);
      if (key == "y_unit_label") units.assign(f.begin() + 1, f.end());
      double v = 0.0;
      if (key == "delta_x" && f.size() > 1 && parse_double(f[1], &v) && v > 0.0) seg_dt = v;
      if (key == "x0" && f.size() > 1 && parse_double(f[1], &v)) x0 = v;
      if (segment == 1 && f.size() > 1) c.header.emplace_back(f[0], trim(f[1]));
    }
    if (i == lines.size()) throw LabDataError(file + ": LVM segment " + std::to_string(segment) + " has no ***End_of_Header***");
    ++i;
    while (i < lines.size() && trim(lines[i]).empty()) ++i;
    if (i == lines.size() || lower(trim(split(lines[i], delim).empty() ? "" : split(lines[i], delim)[0])) != "x_value")
      throw LabDataError(file + ":" + std::to_string(i + 1) + ": LVM segment " + std::to_string(segment) +
                         " has no names line starting X_Value");
    std::vector<std::string> names = split(lines[i], delim);
    // The last name may be a Comment column; units follow the Y columns.
    Columns seg;
    seg.names = names;
    seg.units.assign(names.size(), "");
    seg.units[0] = "s";
    for (std::size_t j = 1; j < names.size() && j - 1 < units.size(); ++j) seg.units[j] = units[j - 1];
    ++i;
    std::size_t stop = i;
    while (stop < lines.size() && !(lower(trim(lines[stop])).rfind("channels", 0) == 0 ||
                                    lower(trim(lines[stop])).rfind("***end_of_header***", 0) == 0))
      ++stop;
    // A new segment's header starts with its Channels line (or blank lines before it).
    read_table(lines, i, delim, file, &seg, stop);
    if (segment == 1) {
      c.names = seg.names;
      c.units = seg.units;
      c.values.assign(seg.names.size(), {});
      c.text = seg.text;
      dt = seg_dt;
    } else if (seg.names != c.names) {
      throw LabDataError(file + ":" + std::to_string(i) + ": LVM segment " + std::to_string(segment) +
                         " has other columns than segment 1");
    }
    const std::size_t rows = seg.line_of.size();
    // The time: the X column, or X0 + k Delta_X where it is empty (X_Columns No).
    std::vector<double> t = seg.text[0] || x_none ? std::vector<double>() : seg.values[0];
    if (t.empty()) {
      if (!(seg_dt > 0.0)) throw LabDataError(file + ": LVM segment " + std::to_string(segment) + " has no X values and no Delta_X");
      for (std::size_t k = 0; k < rows; ++k) t.push_back(x0 + static_cast<double>(k) * seg_dt);
    }
    // Segments that each restart their time are read as one record, each after the last.
    if (!t.empty() && !std::isnan(last_time) && !(t[0] > last_time)) {
      const double step = seg_dt > 0.0 ? seg_dt : dt;
      const double shift = last_time + step - t[0];
      for (double& v : t) v += shift;
      c.notes.push_back("LVM segment " + std::to_string(segment) + " restarts its time: read as following segment " +
                        std::to_string(segment - 1) + " one step later");
    }
    if (!t.empty()) last_time = t.back();
    for (std::size_t j = 0; j < c.names.size(); ++j) {
      if (c.text[j] && j != 0) continue;
      const std::vector<double>& src = j == 0 ? t : seg.values[j];
      c.values[j].insert(c.values[j].end(), src.begin(), src.end());
    }
    c.line_of.insert(c.line_of.end(), seg.line_of.begin(), seg.line_of.end());
    i = stop;
  }
  if (c.names.empty()) throw LabDataError(file + ": the LVM file has no segment of data");
  c.text[0] = false;  // the time, made where the file had none
  if (dt > 0.0) {
    c.header_dt_s = dt;
    c.header_dt_key = "Delta_X";
  }
  c.first_data_line = c.line_of.empty() ? 0 : c.line_of.front();
  return c;
}

}  // namespace shakearray::identify::detail
