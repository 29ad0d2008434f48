add_executable(bench_simulate bench_simulate.cc)
target_include_directories(bench_simulate PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(bench_simulate PRIVATE vida_engine_testing vida_config)
target_compile_definitions(bench_simulate PRIVATE
  VIDA_BENCH_BASELINE="${CMAKE_CURRENT_SOURCE_DIR}/baseline/bench_simulate.txt")

add_executable(bench_surrogate bench_surrogate.cc)
target_link_libraries(bench_surrogate PRIVATE vida_engine)

add_executable(bench_dispersion bench_dispersion.cc)
target_link_libraries(bench_dispersion PRIVATE vida_engine_testing)
