add_executable(vida
  main.cc
  common.cc
  cmd_model.cc
  cmd_records.cc
  cmd_simulate.cc
  cmd_campaign.cc
  cmd_waves.cc
  cmd_chaos.cc
)
target_include_directories(vida PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(vida PRIVATE vida_engine vida_config vida_scheduler vida_worker CLI11::CLI11
  nlohmann_json::nlohmann_json)
