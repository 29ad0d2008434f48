// libFuzzer target: the YAML campaign parser (config::ParseCampaign), which validates the
// model, records, design, stages and execution sections. Record files named by the input are
// looked up under a folder that does not exist, so nothing outside the input is read.
#include <cstddef>
#include <cstdint>
#include <string>

#include "config/campaign_config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  vida::config::CampaignOverrides ov;
  ov.records_root = "/nonexistent/vida-fuzz";
  (void)vida::config::ParseCampaign(text, "/nonexistent/vida-fuzz/fuzz.yaml", ov);
  return 0;
}
