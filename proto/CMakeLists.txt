find_package(OpenSSL REQUIRED)
add_library(vida_proto messages.cc model_json.cc hash.cc peer_text.cc)
target_include_directories(vida_proto PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(vida_proto PUBLIC vida_engine nlohmann_json::nlohmann_json OpenSSL::Crypto)

# CURVE keys (libzmq); kept out of vida_proto so that the decoder builds without ZeroMQ.
if(VIDA_FUZZ)
  return()
endif()
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)
add_library(vida_curve curve.cc)
target_include_directories(vida_curve PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(vida_curve PUBLIC vida_engine PkgConfig::ZMQ)
