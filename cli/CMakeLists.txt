add_executable(vida
  main.cc
  cmd_records.cc
  cmd_campaign.cc
  cmd_stage.cc
  cmd_run.cc
  cmd_scheduler.cc
  cmd_worker.cc
  cmd_keys.cc
  cmd_status.cc
  campaign_run.cc
  campaign_db.cc
  connect.cc
  progress_view.cc
  check_lines.cc
  cmd_waves.cc
  cmd_chaos.cc
  cmd_report.cc
  status_server.cc
  variants_run.cc
)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)  # Debian's libcpp-httplib-dev (a compiled library)
target_include_directories(vida PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(vida PRIVATE VIDA_VERSION="${PROJECT_VERSION}")
target_link_libraries(vida PRIVATE vida_engine vida_config vida_scheduler vida_stages vida_worker vida_report PkgConfig::HTTPLIB CLI11::CLI11
  nlohmann_json::nlohmann_json)

# What the Python module shares with the vida command (cli/api.h): simulate, model info, export.
add_library(vida_cli_core STATIC common.cc cmd_model.cc cmd_simulate.cc cmd_export.cc)
target_include_directories(vida_cli_core PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(vida_cli_core PUBLIC vida_engine vida_config vida_store CLI11::CLI11
  nlohmann_json::nlohmann_json)
vida_pch(vida_cli_core CLI)
target_link_libraries(vida PRIVATE vida_cli_core)
vida_pch(vida CLI)
include(GNUInstallDirs)
install(TARGETS vida RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
