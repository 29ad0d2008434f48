find_package(SQLite3 REQUIRED)
add_library(vida_store store.cc lock.cc results_table.cc result_totals.cc statement.cc reads.cc stage_tables.cc config_history.cc trust.cc)
target_include_directories(vida_store PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(vida_store PUBLIC vida_engine SQLite::SQLite3 PRIVATE nlohmann_json::nlohmann_json)
vida_pch(vida_store SERVICES)

# docs/schema.md's results table, written from the engine's output table (result_schema.h).
add_executable(vida_schema_doc schema_doc_main.cc)
target_link_libraries(vida_schema_doc PRIVATE vida_store)
add_custom_target(schema_doc
  COMMAND vida_schema_doc ${CMAKE_SOURCE_DIR}/docs/schema.md
  COMMENT "Writing the results table of docs/schema.md")
# The tables of `vida export` and the Python module (store/export.h).
target_sources(vida_store PRIVATE export.cc variants.cc)
