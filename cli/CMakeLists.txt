add_executable(vida
  main.cc
  common.cc
  cmd_model.cc
  cmd_records.cc
  cmd_simulate.cc
  cmd_campaign.cc
  cmd_waves.cc
  cmd_chaos.cc
  cmd_report.cc
  status_server.cc
)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)  # Debian's libcpp-httplib-dev (a compiled library)
target_include_directories(vida PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(vida PRIVATE VIDA_VERSION="${PROJECT_VERSION}")
target_link_libraries(vida PRIVATE vida_engine vida_config vida_scheduler vida_worker vida_report PkgConfig::HTTPLIB CLI11::CLI11
  nlohmann_json::nlohmann_json)
include(GNUInstallDirs)
install(TARGETS vida RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
