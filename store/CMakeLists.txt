find_package(SQLite3 REQUIRED)
add_library(vida_store store.cc lock.cc statement.cc reads.cc stage_tables.cc)
target_include_directories(vida_store PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(vida_store PUBLIC vida_engine SQLite::SQLite3 PRIVATE nlohmann_json::nlohmann_json)
