cmake_minimum_required(VERSION 3.25)
project(vida VERSION 0.3.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# ON, OFF or AUTO: AUTO builds the tests when GoogleTest is installed (scripts/setup.sh --test),
# and the benchmarks with the tests, so the light install (scripts/setup.sh) builds `vida`.
set(VIDA_BUILD_TESTS AUTO CACHE STRING "Build the test suite: ON, OFF or AUTO (when GoogleTest is found)")
set(VIDA_BUILD_BENCH AUTO CACHE STRING "Build the benchmarks: ON, OFF or AUTO (with the tests)")
option(VIDA_ENGINE_ONLY "Build only the pure-numerics engine (no ZeroMQ, SQLite, YAML)" OFF)
option(VIDA_FUZZ "Build the libFuzzer targets (clang; ASan + UBSan) and nothing else" OFF)
if(VIDA_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "VIDA_FUZZ needs clang: -DCMAKE_CXX_COMPILER=clang++")
  endif()
  set(VIDA_BUILD_TESTS OFF CACHE BOOL "" FORCE)
  set(VIDA_BUILD_BENCH OFF CACHE BOOL "" FORCE)
  # UBSan would print and go on; aborting makes undefined behaviour a crash libFuzzer reports.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

add_compile_options(-Wall -Wextra -Wpedantic)
# Bit-identical results on every x86-64 worker (exact verification of results relies on it):
# baseline x86-64 code (no -march), and no contraction of a * b + c into FMA, should a later
# flag make FMA instructions available.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  add_compile_options(-ffp-contract=off)
endif()

# Precompiled headers (docs/performance.md, "The first run"): the third-party and standard
# headers every translation unit parses (~100-240k lines each) compiled once per kind of
# target: the engine's (Eigen and the standard library: engine/ stays pure numerics), the
# services' (those and nlohmann/json, cppzmq, yaml-cpp), the command line's (and CLI11).
# vida_pch(TARGET KIND) gives TARGET the precompiled header of KIND, built by the first
# target of that kind and reused by the others. The generated code is the same.
option(VIDA_PCH "Precompiled headers for the heavy third-party headers" ON)
set(VIDA_PCH_ENGINE <algorithm> <array> <cmath> <complex> <cstdint> <functional> <limits>
    <memory> <numbers> <optional> <random> <string> <vector> <Eigen/Core> <Eigen/Dense>)
set(VIDA_PCH_SERVICES ${VIDA_PCH_ENGINE} <chrono> <cstdio> <cstdlib> <filesystem> <fstream>
    <iostream> <map> <sstream> <nlohmann/json.hpp> <zmq.hpp> <yaml-cpp/yaml.h>)
set(VIDA_PCH_CLI ${VIDA_PCH_SERVICES} <CLI/CLI.hpp>)
function(vida_pch target kind)
  if(NOT VIDA_PCH OR VIDA_FUZZ)
    return()
  endif()
  # Executables are compiled -fPIE, libraries -fPIC (the Python module): GCC takes a
  # precompiled header only with the same setting.
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "EXECUTABLE")
    set(owner_key ${kind}_EXE)
  else()
    set(owner_key ${kind})
  endif()
  get_property(owner GLOBAL PROPERTY VIDA_PCH_OWNER_${owner_key})
  if(owner)
    target_precompile_headers(${target} REUSE_FROM ${owner})
  else()
    target_precompile_headers(${target} PRIVATE ${VIDA_PCH_${kind}})
    set_property(GLOBAL PROPERTY VIDA_PCH_OWNER_${owner_key} ${target})
  endif()
endfunction()
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 reports false -Wrestrict positives inside libstdc++'s std::string (GCC bug 105329).
  add_compile_options(-Wno-restrict)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

if(VIDA_BUILD_TESTS STREQUAL "AUTO")
  find_package(GTest QUIET)
  if(GTest_FOUND)
    set(VIDA_BUILD_TESTS ON)
  else()
    set(VIDA_BUILD_TESTS OFF)
    message(STATUS "GoogleTest not found: building vida without the tests (scripts/setup.sh --test installs them)")
  endif()
endif()
if(VIDA_BUILD_BENCH STREQUAL "AUTO")
  set(VIDA_BUILD_BENCH ${VIDA_BUILD_TESTS})
endif()
if(VIDA_BUILD_BENCH AND NOT VIDA_BUILD_TESTS)
  message(FATAL_ERROR "VIDA_BUILD_BENCH needs VIDA_BUILD_TESTS (the benchmarks use engine/testing)")
endif()
if(VIDA_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# Where tests find the shared real records (never copied into the tree).
set(VIDA_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Path to the shared/ folder")

# The Python module (python/, docs/python.md): pybind11 from Debian, for Debian's /usr/bin/python3
# (not a pyenv python on PATH). Without pybind11 it is skipped; everything else builds.
option(VIDA_PYTHON "Build the Python module vida (needs pybind11-dev, python3-dev)" ON)
set(VIDA_PYTHON_MODULE OFF)
if(VIDA_PYTHON AND NOT VIDA_ENGINE_ONLY AND NOT VIDA_FUZZ)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python of the vida module")
  set(PYTHON_EXECUTABLE ${Python3_EXECUTABLE} CACHE FILEPATH "The Python of the vida module")
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG QUIET)
  if(Python3_FOUND AND pybind11_FOUND)
    set(VIDA_PYTHON_MODULE ON)
    # The libraries go into a shared module: position-independent code, without semantic
    # interposition (so calls inside them inline as in a PIE executable, the engine's speed).
    set(CMAKE_POSITION_INDEPENDENT_CODE ON)
    add_compile_options(-fno-semantic-interposition)
    message(STATUS "Python module vida: for ${Python3_EXECUTABLE} (pybind11 ${pybind11_VERSION})")
  elseif(DEFINED ENV{CI} AND NOT "$ENV{CI}" MATCHES "^(0|false)?$")
    # In CI a skipped module would drop the Python tests without a failure.
    message(FATAL_ERROR "Python module vida: pybind11-dev and python3-dev are missing and CI is "
                        "set (scripts/setup.sh --test installs them)")
  else()
    message(STATUS "Python module vida: skipped (install pybind11-dev and python3-dev to build it)")
  endif()
endif()

add_subdirectory(engine)
if(VIDA_FUZZ)
  find_package(yaml-cpp REQUIRED)
  find_package(nlohmann_json 3 REQUIRED)
  add_subdirectory(config)
  add_subdirectory(proto)
  add_subdirectory(fuzz)
elseif(NOT VIDA_ENGINE_ONLY)
  find_package(yaml-cpp REQUIRED)
  find_package(nlohmann_json 3 REQUIRED)
  find_package(CLI11 REQUIRED)
  add_subdirectory(config)
  add_subdirectory(proto)
  add_subdirectory(store)
  add_subdirectory(scheduler)
  add_subdirectory(worker)
  add_subdirectory(stages)
  add_subdirectory(report)
  add_subdirectory(cli)
  if(VIDA_PYTHON_MODULE)
    add_subdirectory(python)
  endif()
  add_subdirectory(fuzz)
  if(VIDA_BUILD_TESTS)
    add_subdirectory(tests)
  endif()
  if(VIDA_BUILD_BENCH)
    add_subdirectory(bench)
  endif()
endif()

# `cmake --install build --prefix P`: P/bin/vida, the example configs and the Slurm scripts in
# P/share/vida, the docs in P/share/doc/vida, the systemd units in P/lib/systemd/system with
# their paths pointed at P (docs/deploy.md).
if(NOT VIDA_FUZZ AND NOT VIDA_ENGINE_ONLY)
  include(GNUInstallDirs)
  install(DIRECTORY configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/vida/configs FILES_MATCHING PATTERN "*.yaml")
  install(PROGRAMS deploy/slurm/vida-campaign.sbatch deploy/slurm/vida-workers.sbatch
          DESTINATION ${CMAKE_INSTALL_DATADIR}/vida/slurm)
  install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
  install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} FILES_MATCHING PATTERN "*.md")
  # The units name /usr/local/bin/vida and /usr/share/doc/vida: rewritten for the prefix the
  # install is run with (--prefix is known only then).
  foreach(unit vida-scheduler.service vida-worker@.service)
    install(CODE "
      set(root \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}\")
      file(READ \"${CMAKE_SOURCE_DIR}/deploy/systemd/${unit}\" text)
      string(REPLACE \"/usr/local/bin/vida\" \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}/vida\" text \"\${text}\")
      string(REPLACE \"file:///usr/share/doc/vida/\" \"file://\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DOCDIR}/\" text \"\${text}\")
      message(STATUS \"Installing: \${root}/lib/systemd/system/${unit}\")
      file(MAKE_DIRECTORY \"\${root}/lib/systemd/system\")
      file(WRITE \"\${root}/lib/systemd/system/${unit}\" \"\${text}\")")
  endforeach()
endif()
