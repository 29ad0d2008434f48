find_package(PkgConfig REQUIRED)
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)
add_library(vida_scheduler campaign.cc campaign_options.cc connections.cc job_book.cc sanity.cc scheduler.cc
  status_summary.cc)
target_include_directories(vida_scheduler PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(vida_scheduler PUBLIC vida_config vida_store vida_proto vida_curve PkgConfig::ZMQ)
vida_pch(vida_scheduler SERVICES)
