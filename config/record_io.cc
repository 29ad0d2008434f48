#include "config/record_io.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string_view>
#include <vector>

#include "config/text_scan.h"

namespace vida::config {

namespace {

// Header lines are short; only this much of one is looked at, so a file without line breaks
// is not copied or searched whole as if it were a header.
constexpr std::size_t kHeaderChars = 512;

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::string Trim(const std::string& s) { return std::string(TrimBlanks(s)); }

// The part of a header line that is looked at, trimmed.
std::string Head(std::string_view line) {
  return std::string(TrimBlanks(line.substr(0, kHeaderChars)));
}

class Source {
 public:
  explicit Source(std::string path) : path_(std::move(path)) {}
  const std::string& path() const { return path_; }
  Error At(size_t line, const std::string& msg) const {
    return Error{path_ + ":" + std::to_string(line) + ": " + msg};
  }
  Error Whole(const std::string& msg) const { return Error{path_ + ": " + msg}; }

 private:
  std::string path_;
};

bool IsSeparator(char c) { return std::isspace(static_cast<unsigned char>(c)) || c == ','; }

// The token at `pos` up to the next blank, for an error message (at most 40 characters).
std::string TokenAt(std::string_view s, size_t pos) {
  size_t e = pos;
  while (e < s.size() && !std::isspace(static_cast<unsigned char>(s[e]))) ++e;
  return std::string(s.substr(pos, std::min<size_t>(e - pos, 40)));
}

// The message for a token ScanNumber did not accept.
std::string Rejected(NumberScan r, const std::string& token) {
  switch (r) {
    case NumberScan::kNonFinite:
      return "value is NaN or infinite";
    case NumberScan::kOutOfRange:
      return "value is out of the range of a double: '" + token + "'";
    default:
      return "not a number: '" + token + "'";
  }
}

// Appends every number on a data line to `out`; numbers may touch ("-1.0E-07-2.0E-07") and
// are separated by blanks or commas. On a token that is not a finite number, the message.
std::optional<std::string> ScanRow(std::string_view line, std::vector<double>& out) {
  size_t p = 0;
  while (true) {
    while (p < line.size() && IsSeparator(line[p])) ++p;
    if (p >= line.size()) return std::nullopt;
    double v = 0;
    const NumberScan r = ScanNumber(line, p, v);
    if (r != NumberScan::kOk) return Rejected(r, TokenAt(line, p));
    out.push_back(v);
  }
}

// The same for fields of `width` characters (blank fields are skipped).
std::optional<std::string> ScanFixedRow(std::string_view line, int width,
                                        std::vector<double>& out) {
  for (size_t i = 0; i < line.size(); i += static_cast<size_t>(width)) {
    const std::string_view field = TrimBlanks(line.substr(i, static_cast<size_t>(width)));
    if (field.empty()) continue;
    size_t p = 0;
    double v = 0;
    const NumberScan r = ScanNumber(field, p, v);
    if (r != NumberScan::kOk || p != field.size())
      return Rejected(r == NumberScan::kOk ? NumberScan::kNotNumber : r, std::string(field));
    out.push_back(v);
  }
  return std::nullopt;
}

// A header scan's test for the first data line: only numbers (finite or not) on it.
bool IsNumericLine(std::string_view t) {
  size_t p = 0;
  bool any = false;
  while (true) {
    while (p < t.size() && IsSeparator(t[p])) ++p;
    if (p >= t.size()) return any;
    double v = 0;
    const NumberScan r = ScanNumber(t, p, v);
    if (r == NumberScan::kNotNumber) return false;
    if (r != NumberScan::kOk)  // NaN, Inf, 1e999: data, which ReadData then rejects by line
      while (p < t.size() && !IsSeparator(t[p])) ++p;
    any = true;
  }
}

struct DataLayout {
  int fixed_width = 0;       // > 0: fields of this many characters
  std::string_view comment;  // lines starting with any of these are skipped
  int column = 0;            // 1-based; 0 = every value on a line is a sample
  std::optional<int> time_column;
};

struct Samples {
  std::vector<double> values;
  std::vector<double> times;  // with a time column, one per value
  size_t last_line = 0;       // line of the last value
  size_t mark_line = 0;       // line of value number `mark` (0-based), if there is one
};

// Reads the data lines from `lines` to the end: all numeric, all finite. The values go straight
// into one vector (no copy per line); `reserve` is a hint of their count. `mark` asks for the
// line of one value, for messages.
Expected<Samples> ReadData(const Source& src, LineCursor lines, const DataLayout& d,
                           std::optional<size_t> mark, size_t reserve) {
  Samples s;
  s.values.reserve(reserve);
  if (d.time_column) s.times.reserve(reserve);
  std::vector<double> row;
  std::string_view line;
  while (lines.Next(line)) {
    const std::string_view t = TrimBlanks(line);
    if (t.empty()) continue;
    if (d.comment.find(t[0]) != std::string_view::npos) continue;
    std::vector<double>& out = d.column == 0 ? s.values : row;
    row.clear();
    const size_t before = s.values.size();
    const auto bad =
        d.fixed_width > 0 ? ScanFixedRow(line, d.fixed_width, out) : ScanRow(line, out);
    if (bad) return src.At(lines.number(), *bad);
    if (d.column != 0) {
      if (static_cast<int>(row.size()) < d.column)
        return src.At(lines.number(), "has " + std::to_string(row.size()) + " columns, column " +
                                          std::to_string(d.column) + " was asked for");
      if (d.time_column) {
        if (static_cast<int>(row.size()) < *d.time_column)
          return src.At(lines.number(), "has no time column " + std::to_string(*d.time_column));
        s.times.push_back(row[static_cast<size_t>(*d.time_column - 1)]);
      }
      s.values.push_back(row[static_cast<size_t>(d.column - 1)]);
    }
    if (s.values.size() == before) continue;
    if (mark && *mark >= before && *mark < s.values.size()) s.mark_line = lines.number();
    s.last_line = lines.number();
  }
  if (s.values.empty()) return src.Whole("no samples (the file has no data lines)");
  return s;
}

// Room for the declared count, but never more than the text could hold (a value takes at least
// two characters), so a false count in a header cannot make the reader ask for gigabytes.
size_t ReserveFor(std::optional<long> npts, const LineCursor& lines) {
  if (!npts || *npts <= 0) return 0;
  return std::min(static_cast<size_t>(*npts), lines.rest().size() / 2 + 1);
}

// Room for one value per line left (a bound for a column of a table), so the vectors never grow
// by copying; pages reserved but not filled cost no memory.
size_t ReserveForRows(const LineCursor& lines) {
  const std::string_view rest = lines.rest();
  const auto lf = static_cast<size_t>(std::count(rest.begin(), rest.end(), '\n'));
  return (lf ? lf : static_cast<size_t>(std::count(rest.begin(), rest.end(), '\r'))) + 1;
}

// REQUIRES: npts >= 0 and the samples were read with mark = npts.
Status CheckCount(const Source& src, const Samples& s, long npts, size_t header_line) {
  const long n = static_cast<long>(s.values.size());
  const std::string declared = "NPTS = " + std::to_string(npts) +
                               (header_line ? " (line " + std::to_string(header_line) + ")" : "");
  if (n < npts)
    return src.At(s.last_line, "has " + std::to_string(n) + " values, fewer than " + declared);
  if (n > npts)
    return src.At(s.mark_line, "has more values than " + declared + ": value " +
                                   std::to_string(npts + 1) + " is here");
  return Status::Ok();
}

Expected<std::string> ReadAll(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Error{path + ": no such file"};
  if (std::filesystem::is_directory(path, ec))
    return Error{path + ": is a directory, not a record"};
  // A device or a pipe (/dev/zero, a FIFO) would be read forever: records are regular files.
  if (!std::filesystem::is_regular_file(path, ec)) return Error{path + ": not a regular file"};
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) return Error{path + ": cannot tell its size: " + ec.message()};
  if (size > kMaxRecordFileBytes)
    return Error{path + ": " + std::to_string(size >> 20) +
                 " MiB is larger than a record file may be (" +
                 std::to_string(kMaxRecordFileBytes >> 20) + " MiB)"};
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot be opened for reading"};
  // One buffer of the file's size, filled in place: the only copy of the text.
  std::string text(static_cast<size_t>(size), '\0');
  in.read(text.data(), static_cast<std::streamsize>(size));
  if (in.bad() || static_cast<std::uintmax_t>(in.gcount()) != size)
    return Error{path + ": read error"};
  return text;
}

Expected<motion::Record> Finish(const Source& src, motion::Record rec, double dt, size_t dt_line,
                                double to_si, double scale) {
  if (!(dt > 0) || !std::isfinite(dt))
    return dt_line ? Expected<motion::Record>(
                         src.At(dt_line, "dt must be > 0, not " + std::to_string(dt)))
                   : Expected<motion::Record>(src.Whole("dt must be > 0"));
  rec.dt = dt;
  for (double& a : rec.accel) a *= to_si * scale;
  if (rec.accel.size() < 2) return src.Whole("needs at least 2 samples");
  rec.name = std::filesystem::path(src.path()).filename().string();
  return rec;
}

// The error of declared units (records.units) that a file's header contradicts.
std::string UnitsContradiction(const std::string& declared, const std::string& header) {
  return "the config declares units " + declared + " but the file's header says " + header +
         ": remove records.units (or the file's units:) to use the header's, or correct the file";
}

// Units named on line 3 of a PEER file.
Expected<double> PeerUnits(const Source& src, std::string_view line3) {
  const std::string l3 = Lower(Head(line3));
  if (l3.find("units of g") != std::string::npos || l3.find("(g)") != std::string::npos ||
      std::regex_search(l3, std::regex("\\bin g\\b")))
    return motion::kStandardGravity;
  if (l3.find("cm/s") != std::string::npos || l3.find("gal") != std::string::npos) return 0.01;
  if (l3.find("m/s") != std::string::npos) return 1.0;
  return src.At(3, "cannot tell the units (expected e.g. 'UNITS OF G'): '" + Head(line3) + "'");
}

Expected<motion::Record> ReadPeer(const Source& src, LineCursor lines, const RecordFormat& f) {
  std::string_view head[4];
  for (std::string_view& h : head)
    if (!lines.Next(h)) return src.Whole("a PEER .AT2 file needs 4 header lines");
  motion::Record rec;
  rec.description = Head(head[1]);
  double to_si;
  if (f.units) {
    auto u = UnitToSi(*f.units);
    if (!u) return src.Whole(u.error());
    to_si = *u;
    // A header that says otherwise is not overridden silently.
    if (auto own = PeerUnits(src, head[2]); own && *own != to_si)
      return src.At(3, UnitsContradiction(*f.units, "'" + Head(head[2]) + "'"));
  } else {
    auto u = PeerUnits(src, head[2]);
    if (!u) return Error{u.error()};
    to_si = *u;
  }
  static const std::regex kNga(R"(NPTS\s*=\s*(\d+)\s*,?\s*DT\s*=\s*([-+0-9.EeDd]+))",
                               std::regex::icase);
  static const std::regex kLegacy(R"(^\s*(\d+)\s+([-+0-9.EeDd]+)\s+NPTS)", std::regex::icase);
  const std::string l4 = Head(head[3]);
  std::smatch m;
  if (!std::regex_search(l4, m, kNga) && !std::regex_search(l4, m, kLegacy))
    return src.At(4, "expected 'NPTS= n, DT= x' on line 4, found '" + l4 + "'");
  const std::optional<long> npts = ParseCount(m[1].str());
  if (!npts) return src.At(4, "NPTS = " + m[1].str() + " is too large to be a count");
  const std::optional<double> header_dt = ParseNumber(m[2].str());
  if (!header_dt) return src.At(4, "DT is not a number: '" + m[2].str() + "'");
  if (!(*header_dt > 0)) return src.At(4, "DT must be > 0, not " + m[2].str());
  const double dt = f.dt.value_or(*header_dt);
  auto s = ReadData(src, lines, DataLayout{f.fixed_width, "", 0, std::nullopt},
                    static_cast<size_t>(*npts), ReserveFor(npts, lines));
  if (!s) return Error{s.error()};
  VIDA_RETURN_IF_ERROR(CheckCount(src, *s, *npts, 4));
  rec.accel = std::move(s->values);
  return Finish(src, std::move(rec), dt, 4, to_si, f.scale);
}

std::string NormKey(std::string_view k) {
  std::string r;
  for (char c : k.substr(0, kHeaderChars))
    if (std::isalnum(static_cast<unsigned char>(c)))
      r.push_back(static_cast<char>(std::toupper(static_cast<unsigned char>(c))));
  return r;
}

// An ESM / ITACA header: "KEY: value" lines up to the first line of numbers.
struct EsmHeader {
  std::optional<long> npts;
  std::optional<double> dt;
  std::optional<std::string> units;
  std::optional<std::string> header_units;  // as the header gives them, whatever f.units says
  size_t units_line = 0;
  size_t npts_line = 0, dt_line = 0;
  std::string description;
  LineCursor data{std::string_view{}};  // at the first data line
};

Expected<EsmHeader> ReadEsmHeader(const Source& src, LineCursor lines, const RecordFormat& f) {
  EsmHeader h;
  h.units = f.units;
  std::string_view line;
  for (LineCursor before = lines; lines.Next(line); before = lines) {
    const std::string_view t = TrimBlanks(line);
    if (!t.empty() && t.find(':') == std::string_view::npos && IsNumericLine(t)) {
      h.data = before;
      return h;
    }
    const size_t n = lines.number();
    const auto colon = t.find(':');
    if (colon == std::string_view::npos) {
      const std::string l = Lower(Head(t));
      if (!h.header_units &&
          (l.find("m/s/s") != std::string::npos || l.find("m/s^2") != std::string::npos ||
           l.find("m/s2") != std::string::npos)) {
        h.header_units = l.find("cm/s") != std::string::npos ? "cm/s2" : "m/s2";
        h.units_line = n;
        if (!h.units) h.units = h.header_units;
      }
      continue;
    }
    const std::string name = Head(t.substr(0, colon));
    const std::string key = NormKey(name);
    const std::string val = Head(t.substr(colon + 1));
    if (key == "NDATA" || key == "NUMBEROFDATA" || key == "NPTS") {
      h.npts = ParseCount(val);
      if (!h.npts) return src.At(n, name + " is not a whole number: '" + val + "'");
      if (*h.npts < 0) return src.At(n, name + " must be >= 0, not " + val);
      h.npts_line = n;
    } else if (key == "SAMPLINGINTERVALS" || key == "TIMEINCREMENTS" || key == "DT") {
      h.dt = ParseNumber(val);
      if (!h.dt) return src.At(n, name + " is not a number: '" + val + "'");
      h.dt_line = n;
    } else if (key == "UNITS") {
      if (!h.header_units) h.header_units = val, h.units_line = n;
      if (!f.units) h.units = val;
    } else if (key == "EVENTNAME" || key == "STATIONCODE" || key == "STATIONCODENAME" ||
               key == "STREAM" || key == "ORIENTATION" || key == "EVENTDATETIME") {
      h.description += (h.description.empty() ? "" : ", ") + val;
    }
  }
  h.data = lines;  // no data lines
  return h;
}

Expected<motion::Record> ReadEsm(const Source& src, LineCursor lines, const RecordFormat& f) {
  auto h = ReadEsmHeader(src, lines, f);
  if (!h) return Error{h.error()};
  if (f.dt) h->dt = f.dt;
  if (!h->dt)
    return src.Whole(
        "no sampling interval in the header (SAMPLING_INTERVAL_S or 'Time Increment (s)')");
  if (!h->units) return src.Whole("no units in the header (UNITS) and none given");
  auto to_si = UnitToSi(*h->units);
  if (!to_si) return src.At(h->dt_line ? h->dt_line : 1, to_si.error());
  if (f.units && h->header_units)
    if (auto own = UnitToSi(*h->header_units); own && *own != *to_si)
      return src.At(h->units_line, UnitsContradiction(*f.units, *h->header_units));
  std::optional<size_t> mark;
  if (h->npts) mark = static_cast<size_t>(*h->npts);
  auto s = ReadData(src, h->data, DataLayout{f.fixed_width, "", 0, std::nullopt}, mark,
                    ReserveFor(h->npts, h->data));
  if (!s) return Error{s.error()};
  if (h->npts) {
    VIDA_RETURN_IF_ERROR(CheckCount(src, *s, *h->npts, h->npts_line));
  }
  motion::Record rec;
  rec.description = h->description;
  rec.accel = std::move(s->values);
  return Finish(src, std::move(rec), *h->dt, h->dt_line, *to_si, f.scale);
}

// The options of a text record that do not depend on the file; messages name the option.
Status CheckTextOptions(const Source& src, const RecordFormat& f) {
  if (f.column < 0 || f.column > kMaxRecordColumn)
    return src.Whole("column must be 1.." + std::to_string(kMaxRecordColumn) +
                     " (or 0 for every value), not " + std::to_string(f.column));
  if (f.time_column) {
    if (*f.time_column < 1 || *f.time_column > kMaxRecordColumn)
      return src.Whole("time_column must be 1.." + std::to_string(kMaxRecordColumn) + ", not " +
                       std::to_string(*f.time_column));
    if (f.column == 0) return src.Whole("column 0 (every value) excludes a time column");
    if (*f.time_column == f.column) return src.Whole("time_column and column are the same column");
  }
  if (f.header_lines < 0)
    return src.Whole("header_lines must be >= 0, not " + std::to_string(f.header_lines));
  if (f.fixed_width < 0)
    return src.Whole("fixed_width must be >= 0, not " + std::to_string(f.fixed_width));
  if (f.npts && *f.npts < 0) return src.Whole("npts must be >= 0, not " + std::to_string(*f.npts));
  return Status::Ok();
}

// dt from a time column, which must step uniformly.
Expected<double> DtFromTimes(const Source& src, LineCursor data, const DataLayout& d,
                             const Samples& s) {
  const std::vector<double>& times = s.times;
  if (times.size() < 2) return src.Whole("needs at least 2 samples");
  const double dt = (times.back() - times.front()) / static_cast<double>(times.size() - 1);
  for (size_t i = 1; i < times.size(); ++i) {
    if (std::abs(times[i] - times[i - 1] - dt) > 1e-6 * std::max(dt, 1e-12) + 1e-9) {
      // Lines are not kept: read again up to row i to name its line.
      auto again = ReadData(src, data, d, i, 0);
      return src.At(again ? again->mark_line : 0,
                    "time step is not uniform (vida needs uniform sampling)");
    }
  }
  return dt;
}

Expected<motion::Record> ReadText(const Source& src, LineCursor lines, const RecordFormat& f) {
  VIDA_RETURN_IF_ERROR(CheckTextOptions(src, f));
  if (!f.units) return src.Whole("text records need their units (g, m/s2, cm/s2, ...)");
  auto to_si = UnitToSi(*f.units);
  if (!to_si) return src.Whole(to_si.error());
  if (!f.dt && !f.time_column) return src.Whole("text records need dt or a time column");
  std::string_view skipped;
  for (int i = 0; i < f.header_lines; ++i)
    if (!lines.Next(skipped))
      return src.Whole("header_lines " + std::to_string(f.header_lines) +
                       " is beyond the end of the file");
  const DataLayout d{f.fixed_width, f.comment, f.column, f.time_column};
  std::optional<size_t> mark;
  if (f.npts) mark = static_cast<size_t>(*f.npts);
  auto s = ReadData(src, lines, d, mark,
                    f.column == 0 ? ReserveFor(f.npts, lines) : ReserveForRows(lines));
  if (!s) return Error{s.error()};
  double dt = f.dt.value_or(0.0);
  if (f.time_column) {
    auto t = DtFromTimes(src, lines, d, *s);
    if (!t) return Error{t.error()};
    dt = *t;
  }
  if (f.npts) {
    VIDA_RETURN_IF_ERROR(CheckCount(src, *s, *f.npts, 0));
  }
  motion::Record rec;
  rec.accel = std::move(s->values);
  return Finish(src, std::move(rec), dt, 0, *to_si, f.scale);
}

// PEER, ESM or text, from the extension and the first lines.
Expected<RecordFormat::Kind> DetectKind(const Source& src, LineCursor lines,
                                        const RecordFormat& f) {
  const std::string ext = Lower(std::filesystem::path(src.path()).extension().string());
  std::string_view line, head4;
  bool keyed = false;
  for (int i = 0; i < 70 && lines.Next(line); ++i) {
    if (i == 3) head4 = line.substr(0, kHeaderChars);
    const auto colon = line.find(':');
    if (colon == std::string_view::npos) continue;
    const std::string k = NormKey(line.substr(0, colon));
    if (k == "NDATA" || k == "NUMBEROFDATA" || k == "SAMPLINGINTERVALS" || k == "TIMEINCREMENTS")
      keyed = true;
  }
  if (ext == ".at2" || Lower(std::string(head4)).find("npts") != std::string::npos)
    return RecordFormat::Kind::kPeer;
  if (keyed) return RecordFormat::Kind::kEsm;
  if (f.dt || f.time_column) return RecordFormat::Kind::kText;
  return src.Whole(
      "cannot tell the format: give format (peer, esm, text) and, for text, dt and units");
}

}  // namespace

Expected<RecordFormat::Kind> ParseFormatKind(const std::string& name) {
  const std::string n = Lower(name);
  if (n == "auto") return RecordFormat::Kind::kAuto;
  if (n == "peer" || n == "at2" || n == "peer-at2") return RecordFormat::Kind::kPeer;
  if (n == "esm" || n == "itaca" || n == "asc") return RecordFormat::Kind::kEsm;
  if (n == "text" || n == "txt") return RecordFormat::Kind::kText;
  return Error{"unknown record format '" + name + "' (peer, esm, text, auto)"};
}

Expected<double> UnitToSi(const std::string& units) {
  std::string u = Lower(Trim(units));
  u.erase(std::remove(u.begin(), u.end(), ' '), u.end());
  auto replace = [&](const std::string& from, const std::string& to) {
    for (auto p = u.find(from); p != std::string::npos; p = u.find(from))
      u.replace(p, from.size(), to);
  };
  replace("/s/s", "/s2");
  replace("**2", "2");
  replace("^2", "2");
  replace("sec", "s");
  if (u == "g") return motion::kStandardGravity;
  if (u == "m/s2") return 1.0;
  if (u == "cm/s2" || u == "gal") return 0.01;
  if (u == "mm/s2") return 0.001;
  if (u == "ft/s2") return 0.3048;
  if (u == "in/s2") return 0.0254;
  return Error{"unknown units '" + units + "' (g, m/s2, cm/s2, mm/s2, gal, ft/s2, in/s2)"};
}

Expected<motion::Record> ReadRecord(const std::string& path, const RecordFormat& f) {
  auto text = ReadAll(path);
  if (!text) return Error{text.error()};
  return ParseRecord(*text, path, f);
}

Expected<motion::Record> ParseRecord(const std::string& text, const std::string& path,
                                     const RecordFormat& f) {
  const Source src(path);
  if (text.empty()) return src.Whole("is empty");
  const LineCursor lines(text);
  RecordFormat::Kind kind = f.kind;
  if (kind == RecordFormat::Kind::kAuto) {
    auto k = DetectKind(src, lines, f);
    if (!k) return Error{k.error()};
    kind = *k;
  }
  switch (kind) {
    case RecordFormat::Kind::kPeer:
      return ReadPeer(src, lines, f);
    case RecordFormat::Kind::kEsm:
      return ReadEsm(src, lines, f);
    default:
      return ReadText(src, lines, f);
  }
}

namespace {

// "5/19/1940" -> "1940-05-19" and its year; a two-digit year is kept as written, with no year.
void SetDate(RecordMetadata& m, const std::smatch& d) {
  const std::string y = d[3].str();
  if (y.size() == 4) {
    char b[16];
    std::snprintf(b, sizeof b, "%s-%02d-%02d", y.c_str(), std::stoi(d[1].str()),
                  std::stoi(d[2].str()));
    m.date = b;
    m.year = std::stoi(y);
  } else {
    m.date = d[0].str();
  }
}

std::optional<std::string> NonEmpty(const std::string& s) {
  const std::string t = Trim(s);
  if (t.empty()) return std::nullopt;
  return t;
}

std::string Join(const std::vector<std::string>& v, size_t from, size_t to) {
  std::string out;
  for (size_t i = from; i < to; ++i) out += (i > from ? ", " : "") + v[i];
  return out;
}

// The index.json entry whose "file" is `path`, or none; an unreadable index is an error.
Expected<std::optional<nlohmann::json>> IndexEntry(const std::filesystem::path& index,
                                                   const std::filesystem::path& record) {
  auto text = ReadAll(index.string());
  if (!text) return Error{text.error()};
  const nlohmann::json j = nlohmann::json::parse(*text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return Error{index.string() + ": is not valid JSON"};
  if (!j.is_array()) return Error{index.string() + ": expected a JSON list of records"};
  std::error_code ec;
  const std::filesystem::path want = std::filesystem::weakly_canonical(record, ec);
  for (size_t i = 0; i < j.size(); ++i) {
    const nlohmann::json& e = j[i];
    if (!e.is_object())
      return Error{index.string() + ": entry " + std::to_string(i + 1) + ": expected an object"};
    if (!e.contains("file") || !e["file"].is_string()) continue;
    const std::filesystem::path f =
        std::filesystem::weakly_canonical(index.parent_path() / e["file"].get<std::string>(), ec);
    if (!ec && f == want) return std::optional<nlohmann::json>(e);
  }
  return std::optional<nlohmann::json>();
}

}  // namespace

RecordMetadata ParseAt2Line2(const std::string& line) {
  std::vector<std::string> f;
  std::string cur;
  for (char c : line.substr(0, kHeaderChars)) {
    if (c == ',') {
      f.push_back(Trim(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  f.push_back(Trim(cur));
  RecordMetadata m;
  static const std::regex kDate(R"(^(\d{1,2})/(\d{1,2})/(\d{4}|\d{2})$)");
  static const std::regex kDateIn(R"((\d{1,2})/(\d{1,2})/(\d{4}|\d{2})\b)");
  std::smatch d;
  if (f.size() >= 4 && std::regex_match(f[1], d, kDate)) {
    // NGA: event, date, station (which may hold commas), component.
    m.event = NonEmpty(f[0]);
    SetDate(m, d);
    m.station = NonEmpty(Join(f, 2, f.size() - 1));
    m.component = NonEmpty(f.back());
  } else if (f.size() >= 3 && std::regex_search(f[0], d, kDateIn)) {
    // Legacy: "EVENT M/D/YY HHMM", station, "COMPONENT (STATION NUMBER)".
    m.event = NonEmpty(f[0].substr(0, static_cast<size_t>(d.position(0))));
    SetDate(m, d);
    m.station = NonEmpty(Join(f, 1, f.size() - 1));
    std::string comp = f.back();
    comp = comp.substr(0, comp.find_first_of(" \t("));
    m.component = NonEmpty(comp);
  } else {
    return m;
  }
  if (m.event || m.station || m.component) m.source = "AT2 header";
  return m;
}

Expected<RecordMetadata> RecordMetadataFor(const std::string& path, const RecordFormat& format,
                                           const motion::Record& record) {
  RecordMetadata m;
  const std::filesystem::path p(path);
  const bool peer =
      format.kind == RecordFormat::Kind::kPeer ||
      (format.kind == RecordFormat::Kind::kAuto && Lower(p.extension().string()) == ".at2");
  if (peer) m = ParseAt2Line2(record.description);
  std::filesystem::path dir = p.parent_path();
  for (int up = 0; up < 3; ++up) {
    const std::filesystem::path index =
        (dir.empty() ? std::filesystem::path(".") : dir) / "index.json";
    std::error_code ec;
    if (std::filesystem::is_regular_file(index, ec)) {
      auto e = IndexEntry(index, p);
      if (!e) return Error{e.error()};
      if (*e) {
        const nlohmann::json& j = **e;
        const std::string where = index.string() + ": entry for " + j["file"].get<std::string>();
        auto text = [&](const char* key, std::optional<std::string>& out) -> Status {
          if (!j.contains(key) || j[key].is_null()) return Status::Ok();
          if (!j[key].is_string()) return Error{where + ": " + key + ": expected a string"};
          out = NonEmpty(j[key].get<std::string>());
          return Status::Ok();
        };
        for (auto [key, out] : {std::pair{"event", &m.event}, std::pair{"station", &m.station},
                                std::pair{"component", &m.component}, std::pair{"date", &m.date}})
          VIDA_RETURN_IF_ERROR(text(key, *out));
        if (j.contains("magnitude") && !j["magnitude"].is_null()) {
          if (!j["magnitude"].is_number() || !std::isfinite(j["magnitude"].get<double>()))
            return Error{where + ": magnitude: expected a number"};
          m.magnitude = j["magnitude"].get<double>();
        }
        if (j.contains("year") && !j["year"].is_null()) {
          if (!j["year"].is_number_integer()) return Error{where + ": year: expected an integer"};
          m.year = j["year"].get<int>();
        }
        m.source = m.source ? *m.source + " + index.json" : "index.json";
        break;
      }
    }
    if (dir.empty() || dir == dir.parent_path()) break;
    dir = dir.parent_path();
  }
  return m;
}

Status WriteAt2(const std::string& path, const motion::Record& r) {
  std::ofstream out(path, std::ios::binary);
  if (!out) return Error{path + ": cannot be opened for writing"};
  out << "VIDA SYNTHETIC GROUND MOTION RECORD\n";
  out << (r.description.empty() ? r.name : r.description) << "\n";
  out << "ACCELERATION TIME SERIES IN UNITS OF G\n";
  char buf[64];
  std::snprintf(buf, sizeof buf, "NPTS= %7zu, DT= %.6f SEC\n", r.accel.size(), r.dt);
  out << buf;
  for (size_t i = 0; i < r.accel.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%18.10E", r.accel[i] / motion::kStandardGravity);
    out << buf << ((i % 5 == 4 || i + 1 == r.accel.size()) ? "\n" : "");
  }
  out.flush();
  if (!out) return Error{path + ": write failed"};
  return Status::Ok();
}

}  // namespace vida::config
