#include "config/record_io.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <vector>

namespace vida::config {

namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

// Splits on LF, CRLF or CR.
std::vector<std::string> SplitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::string cur;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n' || c == '\r') {
      lines.push_back(cur);
      cur.clear();
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
    } else {
      cur.push_back(c);
    }
  }
  if (!cur.empty()) lines.push_back(cur);
  return lines;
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

// Parses every number on a line, numbers may touch ("-1.0E-07-2.0E-07"). Returns false on a
// token that is not a number.
bool ScanNumbers(const std::string& line, std::vector<double>& out, std::string& bad) {
  const char* p = line.c_str();
  const char* end = p + line.size();
  while (p < end) {
    while (p < end && (std::isspace(static_cast<unsigned char>(*p)) || *p == ',')) ++p;
    if (p >= end) break;
    char* q = nullptr;
    errno = 0;
    const double v = std::strtod(p, &q);
    if (q == p) {
      const char* e = p;
      while (e < end && !std::isspace(static_cast<unsigned char>(*e))) ++e;
      bad.assign(p, e);
      return false;
    }
    out.push_back(v);
    p = q;
  }
  return true;
}

bool FixedFields(const std::string& line, int width, std::vector<double>& out, std::string& bad) {
  for (size_t i = 0; i < line.size(); i += static_cast<size_t>(width)) {
    const std::string field = Trim(line.substr(i, static_cast<size_t>(width)));
    if (field.empty()) continue;
    char* q = nullptr;
    const double v = std::strtod(field.c_str(), &q);
    if (q == field.c_str() || *q != '\0') {
      bad = field;
      return false;
    }
    out.push_back(v);
  }
  return true;
}

struct Samples {
  std::vector<double> values;
  std::vector<size_t> line_of;  // line number (1-based) of each value
};

// Reads data lines [first, end) into values; all-numeric check, NaN/Inf check.
Expected<Samples> ReadData(const Source& src, const std::vector<std::string>& lines, size_t first,
                           int fixed_width, const std::string& comment, int column,
                           std::optional<int> time_column, std::vector<double>* times) {
  Samples s;
  std::vector<double> row;
  std::string bad;
  for (size_t i = first; i < lines.size(); ++i) {
    const std::string t = Trim(lines[i]);
    if (t.empty()) continue;
    if (!comment.empty() && comment.find(t[0]) != std::string::npos) continue;
    row.clear();
    const bool ok = fixed_width > 0 ? FixedFields(lines[i], fixed_width, row, bad)
                                    : ScanNumbers(lines[i], row, bad);
    if (!ok) return src.At(i + 1, "not a number: '" + bad + "'");
    for (double v : row)
      if (!std::isfinite(v)) return src.At(i + 1, "value is NaN or infinite");
    if (column == 0) {  // every value on the line is a sample (PEER, ESM)
      for (double v : row) {
        s.values.push_back(v);
        s.line_of.push_back(i + 1);
      }
      continue;
    }
    if (static_cast<int>(row.size()) < column)
      return src.At(i + 1, "has " + std::to_string(row.size()) + " columns, column " +
                               std::to_string(column) + " was asked for");
    s.values.push_back(row[static_cast<size_t>(column - 1)]);
    s.line_of.push_back(i + 1);
    if (time_column) {
      if (static_cast<int>(row.size()) < *time_column)
        return src.At(i + 1, "has no time column " + std::to_string(*time_column));
      times->push_back(row[static_cast<size_t>(*time_column - 1)]);
    }
  }
  if (s.values.empty()) return src.Whole("no samples (the file has no data lines)");
  return s;
}

Expected<bool> CheckCount(const Source& src, const Samples& s, long npts, size_t header_line,
                          size_t last_line) {
  const long n = static_cast<long>(s.values.size());
  if (n < npts)
    return src.At(last_line, "has " + std::to_string(n) + " values, fewer than NPTS = " +
                                 std::to_string(npts) + " (line " + std::to_string(header_line) + ")");
  if (n > npts)
    return src.At(s.line_of[static_cast<size_t>(npts)],
                  "has more values than NPTS = " + std::to_string(npts) + " (line " +
                      std::to_string(header_line) + "): value " + std::to_string(npts + 1) +
                      " is here");
  return true;
}

Expected<std::string> ReadAll(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Error{path + ": no such file"};
  if (std::filesystem::is_directory(path, ec)) return Error{path + ": is a directory, not a record"};
  // A device or a pipe (/dev/zero, a FIFO) would be read forever: records are regular files.
  if (!std::filesystem::is_regular_file(path, ec)) return Error{path + ": not a regular file"};
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec && size > kMaxRecordFileBytes)
    return Error{path + ": " + std::to_string(size >> 20) + " MiB is larger than a record file may be (" +
                 std::to_string(kMaxRecordFileBytes >> 20) + " MiB)"};
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot be opened for reading"};
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return Error{path + ": read error"};
  return ss.str();
}

Expected<motion::Record> Finish(const Source& src, motion::Record rec, double dt, size_t dt_line,
                                double to_si, double scale) {
  if (!(dt > 0) || !std::isfinite(dt))
    return dt_line ? Expected<motion::Record>(src.At(dt_line, "dt must be > 0, not " + std::to_string(dt)))
                   : Expected<motion::Record>(src.Whole("dt must be > 0"));
  rec.dt = dt;
  for (double& a : rec.accel) a *= to_si * scale;
  if (rec.accel.size() < 2) return src.Whole("needs at least 2 samples");
  rec.name = std::filesystem::path(src.path()).filename().string();
  return rec;
}

Expected<motion::Record> ReadPeer(const Source& src, const std::vector<std::string>& lines,
                                  const RecordFormat& f) {
  if (lines.size() < 4) return src.Whole("a PEER .AT2 file needs 4 header lines");
  motion::Record rec;
  rec.description = Trim(lines[1]);
  double to_si;
  if (f.units) {
    auto u = UnitToSi(*f.units);
    if (!u) return src.Whole(u.error());
    to_si = *u;
  } else {
    const std::string l3 = Lower(lines[2]);
    if (l3.find("units of g") != std::string::npos || l3.find("(g)") != std::string::npos ||
        std::regex_search(l3, std::regex("\\bin g\\b"))) {
      to_si = motion::kStandardGravity;
    } else if (l3.find("cm/s") != std::string::npos || l3.find("gal") != std::string::npos) {
      to_si = 0.01;
    } else if (l3.find("m/s") != std::string::npos) {
      to_si = 1.0;
    } else {
      return src.At(3, "cannot tell the units (expected e.g. 'UNITS OF G'): '" + Trim(lines[2]) + "'");
    }
  }
  static const std::regex kNga(R"(NPTS\s*=\s*(\d+)\s*,?\s*DT\s*=\s*([-+0-9.EeDd]+))",
                               std::regex::icase);
  static const std::regex kLegacy(R"(^\s*(\d+)\s+([-+0-9.Ee]+)\s+NPTS)", std::regex::icase);
  std::smatch m;
  long npts;
  double dt;
  if (std::regex_search(lines[3], m, kNga) || std::regex_search(lines[3], m, kLegacy)) {
    // strtol saturates (no exception) on a count too long to be one; CheckCount then says so.
    npts = std::strtol(m[1].str().c_str(), nullptr, 10);
    dt = std::strtod(m[2].str().c_str(), nullptr);
  } else {
    return src.At(4, "expected 'NPTS= n, DT= x' on line 4, found '" + Trim(lines[3]) + "'");
  }
  if (!(dt > 0)) return src.At(4, "DT must be > 0, not " + m[2].str());
  if (f.dt) dt = *f.dt;
  auto s = ReadData(src, lines, 4, f.fixed_width, "", 0, std::nullopt, nullptr);
  if (!s) return Error{s.error()};
  if (auto c = CheckCount(src, *s, npts, 4, s->line_of.back()); !c) return Error{c.error()};
  rec.accel = std::move(s->values);
  return Finish(src, std::move(rec), dt, 4, to_si, f.scale);
}

std::string NormKey(const std::string& k) {
  std::string r;
  for (char c : k)
    if (std::isalnum(static_cast<unsigned char>(c))) r.push_back(static_cast<char>(std::toupper(static_cast<unsigned char>(c))));
  return r;
}

Expected<motion::Record> ReadEsm(const Source& src, const std::vector<std::string>& lines,
                                 const RecordFormat& f) {
  std::optional<long> npts;
  std::optional<double> dt;
  std::optional<std::string> units = f.units;
  size_t npts_line = 0, dt_line = 0, first = 0;
  std::string description;
  std::vector<double> probe;
  std::string bad;
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::string t = Trim(lines[i]);
    probe.clear();
    if (!t.empty() && ScanNumbers(t, probe, bad) && !probe.empty() && t.find(':') == std::string::npos) {
      first = i;
      break;
    }
    first = i + 1;
    const auto colon = t.find(':');
    if (colon == std::string::npos) {
      const std::string l = Lower(t);
      if (!units) {
        if (l.find("m/s/s") != std::string::npos || l.find("m/s^2") != std::string::npos ||
            l.find("m/s2") != std::string::npos)
          units = l.find("cm/s") != std::string::npos ? "cm/s2" : "m/s2";
      }
      continue;
    }
    const std::string key = NormKey(t.substr(0, colon));
    const std::string val = Trim(t.substr(colon + 1));
    if (key == "NDATA" || key == "NUMBEROFDATA" || key == "NPTS") {
      npts = std::strtol(val.c_str(), nullptr, 10);
      npts_line = i + 1;
    } else if (key == "SAMPLINGINTERVALS" || key == "TIMEINCREMENTS" || key == "DT") {
      dt = std::strtod(val.c_str(), nullptr);
      dt_line = i + 1;
    } else if (key == "UNITS" && !f.units) {
      units = val;
    } else if (key == "EVENTNAME" || key == "STATIONCODE" || key == "STATIONCODENAME" ||
               key == "STREAM" || key == "ORIENTATION" || key == "EVENTDATETIME") {
      description += (description.empty() ? "" : ", ") + val;
    }
  }
  if (f.dt) dt = f.dt;
  if (!dt) return src.Whole("no sampling interval in the header (SAMPLING_INTERVAL_S or 'Time Increment (s)')");
  if (!units) return src.Whole("no units in the header (UNITS) and none given");
  auto to_si = UnitToSi(*units);
  if (!to_si) return src.At(dt_line ? dt_line : 1, to_si.error());
  auto s = ReadData(src, lines, first, f.fixed_width, "", 0, std::nullopt, nullptr);
  if (!s) return Error{s.error()};
  if (npts) {
    if (auto c = CheckCount(src, *s, *npts, npts_line, s->line_of.back()); !c) return Error{c.error()};
  }
  motion::Record rec;
  rec.description = description;
  rec.accel = std::move(s->values);
  return Finish(src, std::move(rec), *dt, dt_line, *to_si, f.scale);
}

Expected<motion::Record> ReadText(const Source& src, const std::vector<std::string>& lines,
                                  const RecordFormat& f) {
  if (!f.units) return src.Whole("text records need their units (g, m/s2, cm/s2, ...)");
  auto to_si = UnitToSi(*f.units);
  if (!to_si) return src.Whole(to_si.error());
  if (!f.dt && !f.time_column) return src.Whole("text records need dt or a time column");
  if (f.column < 0) return src.Whole("column must be >= 1 (or 0 for every value)");
  if (f.column == 0 && f.time_column) return src.Whole("column 0 (every value) excludes a time column");
  if (f.header_lines < 0 || static_cast<size_t>(f.header_lines) > lines.size())
    return src.Whole("header_lines " + std::to_string(f.header_lines) + " is beyond the end of the file");
  std::vector<double> times;
  auto s = ReadData(src, lines, static_cast<size_t>(f.header_lines), f.fixed_width, f.comment,
                    f.column, f.time_column, &times);
  if (!s) return Error{s.error()};
  double dt = f.dt.value_or(0.0);
  if (f.time_column) {
    if (times.size() < 2) return src.Whole("needs at least 2 samples");
    dt = (times.back() - times.front()) / static_cast<double>(times.size() - 1);
    for (size_t i = 1; i < times.size(); ++i) {
      if (std::abs(times[i] - times[i - 1] - dt) > 1e-6 * std::max(dt, 1e-12) + 1e-9)
        return src.At(s->line_of[i], "time step is not uniform (vida needs uniform sampling)");
    }
  }
  if (f.npts) {
    if (auto c = CheckCount(src, *s, *f.npts, 0, s->line_of.back()); !c) return Error{c.error()};
  }
  motion::Record rec;
  rec.accel = std::move(s->values);
  return Finish(src, std::move(rec), dt, 0, *to_si, f.scale);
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
    for (auto p = u.find(from); p != std::string::npos; p = u.find(from)) u.replace(p, from.size(), to);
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

Expected<motion::Record> ParseRecord(const std::string& content, const std::string& path, const RecordFormat& f) {
  const std::string* text = &content;
  const Source src(path);
  if (text->empty()) return src.Whole("is empty");
  const std::vector<std::string> lines = SplitLines(*text);
  RecordFormat::Kind kind = f.kind;
  if (kind == RecordFormat::Kind::kAuto) {
    const std::string ext = Lower(std::filesystem::path(path).extension().string());
    const std::string head = lines.size() >= 4 ? lines[3] : "";
    if (ext == ".at2" || std::regex_search(head, std::regex("NPTS", std::regex::icase))) {
      kind = RecordFormat::Kind::kPeer;
    } else {
      bool keyed = false;
      for (size_t i = 0; i < std::min<size_t>(lines.size(), 70); ++i) {
        const std::string k = NormKey(lines[i].substr(0, lines[i].find(':')));
        if (lines[i].find(':') != std::string::npos &&
            (k == "NDATA" || k == "NUMBEROFDATA" || k == "SAMPLINGINTERVALS" || k == "TIMEINCREMENTS"))
          keyed = true;
      }
      if (keyed) {
        kind = RecordFormat::Kind::kEsm;
      } else if (f.dt || f.time_column) {
        kind = RecordFormat::Kind::kText;
      } else {
        return src.Whole("cannot tell the format: give format (peer, esm, text) and, for text, dt and units");
      }
    }
  }
  switch (kind) {
    case RecordFormat::Kind::kPeer: return ReadPeer(src, lines, f);
    case RecordFormat::Kind::kEsm: return ReadEsm(src, lines, f);
    default: return ReadText(src, lines, f);
  }
}

Expected<bool> WriteAt2(const std::string& path, const motion::Record& r) {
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
  return true;
}

}  // namespace vida::config
