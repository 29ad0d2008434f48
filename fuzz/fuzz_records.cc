// libFuzzer target: every record reader (config::ParseRecord). The first byte picks the
// reader and its options: PEER .AT2, ESM/ITACA, generic text (with or without a time column,
// fixed-width fields, every-value columns) or detection from the content.
#include <cstddef>
#include <cstdint>
#include <string>

#include "config/record_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  using vida::config::RecordFormat;
  RecordFormat f;
  const std::uint8_t sel = data[0];
  std::string name = "fuzz.txt";
  switch (sel % 6) {
    case 0:
      f.kind = RecordFormat::Kind::kPeer;
      name = "fuzz.AT2";
      break;
    case 1:
      f.kind = RecordFormat::Kind::kEsm;
      name = "fuzz.ASC";
      break;
    case 2:
      f.kind = RecordFormat::Kind::kText;
      f.dt = 0.01;
      f.units = "g";
      break;
    case 3:
      f.kind = RecordFormat::Kind::kText;
      f.time_column = 1;
      f.column = 2;
      f.units = "cm/s2";
      break;
    case 4:
      f.kind = RecordFormat::Kind::kText;
      f.dt = 0.005;
      f.units = "m/s2";
      f.column = 0;
      f.fixed_width = 10;
      break;
    default:
      f.kind = RecordFormat::Kind::kAuto;
      break;
  }
  f.header_lines = (sel >> 3) % 4;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  (void)vida::config::ParseRecord(text, name, f);
  return 0;
}
