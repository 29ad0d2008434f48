// libFuzzer target: the wire decoder (proto::Decode) and the job and result parsers on
// whatever it accepts. Input: frames separated by the byte 0x00 (a frame may hold anything
// else; the samples frame of RECORD is raw bytes).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "proto/messages.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> frames(1);
  for (std::size_t i = 0; i < size; ++i) {
    if (data[i] == 0 && frames.size() < 8)
      frames.emplace_back();
    else
      frames.back().push_back(static_cast<char>(data[i]));
  }
  auto m = vida::proto::Decode(frames);
  if (!m) return 0;
  // Whatever decodes (its jobs and results parsed by Decode itself) must encode again.
  (void)vida::proto::Encode(*m);
  return 0;
}
