# vida_report: the campaign database as report data, and the self-contained HTML page
# (plotly.js from the npm registry, pinned in package-lock.json, embedded at build time).
enable_language(ASM)
set(VIDA_PLOTLY_JS ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/plotly.js-dist-min/plotly.min.js)
if(NOT EXISTS ${VIDA_PLOTLY_JS})
  message(FATAL_ERROR "${VIDA_PLOTLY_JS} is missing: run `npm ci --prefix report` (scripts/setup.sh does)")
endif()
configure_file(assets.S.in ${CMAKE_CURRENT_BINARY_DIR}/assets.S @ONLY)
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/assets.S PROPERTIES
  OBJECT_DEPENDS "${VIDA_PLOTLY_JS};${CMAKE_CURRENT_SOURCE_DIR}/report.js;${CMAKE_CURRENT_SOURCE_DIR}/report.css;${CMAKE_CURRENT_SOURCE_DIR}/variants.js")
add_library(vida_report report_data.cc record_label.cc time_history.cc html.cc variants_report.cc
  ${CMAKE_CURRENT_BINARY_DIR}/assets.S)
target_include_directories(vida_report PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(vida_report PUBLIC vida_scheduler vida_config vida_store vida_proto
  nlohmann_json::nlohmann_json)
vida_pch(vida_report SERVICES)
