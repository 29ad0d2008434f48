cmake_minimum_required(VERSION 3.25)
project(vida VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VIDA_BUILD_TESTS "Build the test suite" ON)
option(VIDA_BUILD_BENCH "Build the benchmarks" ON)
option(VIDA_ENGINE_ONLY "Build only the pure-numerics engine (no ZeroMQ, SQLite, YAML)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

if(VIDA_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# Where tests find the shared real records (never copied into the tree).
set(VIDA_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Path to the shared/ folder")

add_subdirectory(engine)
if(NOT VIDA_ENGINE_ONLY)
  find_package(yaml-cpp REQUIRED)
  find_package(nlohmann_json 3 REQUIRED)
  find_package(CLI11 REQUIRED)
  add_subdirectory(config)
  add_subdirectory(cli)
  if(VIDA_BUILD_TESTS)
    add_subdirectory(tests)
  endif()
  if(VIDA_BUILD_BENCH)
    add_subdirectory(bench)
  endif()
endif()
