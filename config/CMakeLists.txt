# vida_config: files -> validated option structs (YAML, record formats).
add_library(vida_config
  yaml_reader.cc
  model_config.cc
  record_io.cc
  text_scan.cc
  campaign_config.cc
  job_estimate.cc
  unit_sanity.cc
  hazard_io.cc
  hazard_config.cc
)
target_link_libraries(vida_config PUBLIC vida_engine yaml-cpp PRIVATE nlohmann_json::nlohmann_json)
vida_pch(vida_config SERVICES)
