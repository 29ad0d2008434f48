find_package(OpenSSL REQUIRED)
add_library(vida_proto messages.cc model_json.cc hash.cc)
target_include_directories(vida_proto PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(vida_proto PUBLIC vida_engine nlohmann_json::nlohmann_json OpenSSL::Crypto)
