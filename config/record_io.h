// Reading ground-motion records from the formats engineers have, and writing them back.
// Every fault is an error naming the file and, where it has one, the line.
//
//   peer  PEER NGA .AT2: 4 header lines, units on line 3, NPTS and DT on line 4 (NGA-West2
//         "NPTS= n, DT= x SEC", and the legacy "n x NPTS, DT" layout); values in g.
//   esm   ESM / ITACA ASCII and their re-formatted variants: "KEY: value" header lines
//         (NDATA or "Number of Data", SAMPLING_INTERVAL_S or "Time Increment (s)", UNITS),
//         then the samples, whitespace-separated or in fixed-width fields that touch.
//   text  generic columns: dt, units, header lines, column, fixed width, comment prefix,
//         optional time column - all from options.
// Line endings may be LF, CRLF, CR or CR CR LF (every CR ends a line). Numbers may use Fortran's
// D exponent (.1000D-01 = 0.01), in headers and data. The file is read into one buffer and
// scanned in place: memory is the file plus the samples.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "engine/common/expected.h"
#include "engine/motion/record.h"

namespace vida::config {

// The largest record file read (a 2^24-sample record in text is ~300 MiB).
inline constexpr std::uintmax_t kMaxRecordFileBytes = std::uintmax_t{1} << 30;
// The widest table a text record may have: a column beyond it is a typo, not a file.
inline constexpr int kMaxRecordColumn = 10000;

struct RecordFormat {
  enum class Kind { kAuto, kPeer, kEsm, kText };
  Kind kind = Kind::kAuto;
  // Options of `text` (and overrides for the others where they make sense).
  std::optional<double> dt;          // s
  std::optional<std::string> units;  // g, m/s2, cm/s2, mm/s2, gal, ft/s2, in/s2
  int header_lines = 0;              // lines skipped before the data
  int column = 1;                    // 1-based column of the acceleration; 0 = every
                                     // value on a line is a sample, in order
                                     // (0..kMaxRecordColumn)
  std::optional<int> time_column;    // 1-based, != column; dt from the times (must be
                                     // uniform) (1..kMaxRecordColumn)
  int fixed_width = 0;               // > 0: fields of this many characters; 0: blanks
  std::string comment = "#%";        // lines starting with any of these are skipped
  std::optional<long> npts;          // expected number of samples
  double scale = 1.0;                // extra factor on the samples
};

// "peer" | "esm" | "text" | "auto" -> kind.
Expected<RecordFormat::Kind> ParseFormatKind(const std::string& name);

// Multiplier from the named unit to m/s^2.
Expected<double> UnitToSi(const std::string& units);

Expected<motion::Record> ReadRecord(const std::string& path, const RecordFormat& format = {});
// The same for a file's content already in memory; `path` names it in errors and its
// extension helps tell the format.
Expected<motion::Record> ParseRecord(const std::string& text, const std::string& path,
                                     const RecordFormat& format = {});

// What is known of a record's earthquake and station. Each field is none when not known (never
// a guess): a legacy two-digit year gives no `year`, a file without a parsable header nothing.
struct RecordMetadata {
  std::optional<std::string> event;      // "Imperial Valley-02"
  std::optional<std::string> date;       // ISO yyyy-mm-dd when the header has a 4-digit year,
                                         // else as written ("5/19/40")
  std::optional<int> year;               // from the date or index.json
  std::optional<std::string> station;    // "El Centro Array #9"
  std::optional<std::string> component;  // "180", "NS", "E"
  std::optional<double> magnitude;       // moment magnitude, from index.json only
  // Where the values came from: "AT2 header", "index.json", "AT2 header + index.json"; none
  // when nothing is known.
  std::optional<std::string> source;
};

// Line 2 of a PEER .AT2 file: "EVENT, M/D/YYYY, STATION, COMPONENT" (NGA) or the legacy
// "EVENT M/D/YY HHMM, STATION, COMPONENT (...)". A line in neither layout gives nothing.
RecordMetadata ParseAt2Line2(const std::string& line);

// The metadata of the record read from `path` (`record` as ReadRecord returned it): line 2 of
// a PEER file's header (format peer, or auto with a .AT2 name), then the entry of an index.json
// in the record's folder or one of its two parents whose "file" names this record (relative to
// the index's folder), whose keys event, year, magnitude, station, component replace the
// header's. An index.json that is not a JSON list of objects is an error naming it.
Expected<RecordMetadata> RecordMetadataFor(const std::string& path, const RecordFormat& format,
                                           const motion::Record& record);

// Writes a PEER-style .AT2 file (values in g) that ReadRecord reads back.
Status WriteAt2(const std::string& path, const motion::Record& record);

}  // namespace vida::config
