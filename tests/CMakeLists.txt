# Tests above the engine: config and record readers, the CLI end to end.
add_executable(vida_tests
  record_io_test.cc
  record_metadata_test.cc
  text_scan_test.cc
  model_config_test.cc
  spectrum_real_record_test.cc
  contact_steps_real_record_test.cc
  proto_test.cc
  peer_text_test.cc
  connections_test.cc
  store_test.cc
  store_reads_test.cc
  job_id_index_test.cc
  config_history_test.cc
  campaign_config_test.cc
  intensity_campaign_test.cc
  hazard_test.cc
  curve_test.cc
  result_schema_test.cc
  report_data_test.cc
)
target_include_directories(vida_tests PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(vida_tests PRIVATE vida_config vida_scheduler vida_report vida_engine_testing nlohmann_json::nlohmann_json
  GTest::gtest_main)
target_compile_definitions(vida_tests PRIVATE
  VIDA_SHARED_DIR="${VIDA_SHARED_DIR}"
  VIDA_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(vida_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# The exact integrator's results frozen before its speed-up (docs/performance.md).
add_executable(exact_golden_test exact_golden_test.cc)
target_include_directories(exact_golden_test PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(exact_golden_test PRIVATE vida_config vida_engine_testing GTest::gtest_main)
target_compile_definitions(exact_golden_test PRIVATE VIDA_SHARED_DIR="${VIDA_SHARED_DIR}")
gtest_discover_tests(exact_golden_test TEST_PREFIX "exact_golden." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300)

# The scheduler's decisions (scheduler/job_book) with a fake clock: milliseconds, no root.
add_executable(job_book_test job_book_test.cc)
target_include_directories(job_book_test PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(job_book_test PRIVATE vida_scheduler GTest::gtest_main)
gtest_discover_tests(job_book_test TEST_PREFIX "job_book." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300)

# `vida worker` whose runner fails or kills the process on the jobs named (--fail-on, --die-on):
# the dying or failing worker of the multi-process tests (VIDA_TEST_WORKER, tests/harness.py).
add_executable(vida_test_worker test_worker_main.cc)
target_include_directories(vida_test_worker PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(vida_test_worker PRIVATE vida_worker CLI11::CLI11)

# The worker's decisions (worker/worker_book) with a fake clock, milliseconds and no sockets; its
# default job runner (worker/job_runner).
add_executable(worker_test worker_book_test.cc job_runner_test.cc)
target_include_directories(worker_test PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(worker_test PRIVATE vida_worker vida_config GTest::gtest_main)
target_compile_definitions(worker_test PRIVATE VIDA_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(worker_test TEST_PREFIX "worker." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300)

# result_totals against the results on the paths where they could part (store/result_totals.h).
add_executable(result_totals_test result_totals_test.cc)
target_include_directories(result_totals_test PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(result_totals_test PRIVATE vida_store GTest::gtest_main)
gtest_discover_tests(result_totals_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

add_test(NAME cli_end_to_end
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:vida> ${CMAKE_SOURCE_DIR})
set_tests_properties(cli_end_to_end PROPERTIES TIMEOUT 300 ENVIRONMENT "VIDA_SHARED_DIR=${VIDA_SHARED_DIR}")

# Multi-process campaigns on loopback (Debian's python3 with python3-zmq).
add_test(NAME campaign_end_to_end
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/campaign_test.py $<TARGET_FILE:vida> ${CMAKE_SOURCE_DIR})
# Timing-sensitive (heartbeats, kills): never beside the CPU-heavy engine tests.
set_tests_properties(campaign_end_to_end PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE
  ENVIRONMENT "VIDA_TEST_WORKER=$<TARGET_FILE:vida_test_worker>")

# The intensity measures (docs/intensity.md): Sa_avg through IDA and fragility, PGA and PGV
# scaling against the stored samples, keyed faults (exit 2). Embedded runs on loopback.
add_test(NAME intensity_end_to_end
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/intensity_test.py $<TARGET_FILE:vida> ${CMAKE_SOURCE_DIR})
set_tests_properties(intensity_end_to_end PROPERTIES TIMEOUT 300)

# One campaign per database, one writer: changed inputs refused or kept apart
# (--new-campaign), a second scheduler refused, a database deleted or moved mid-run, exit code 3
# on an interrupt, readers on a read-only folder (a bind mount in a private namespace: root).
add_test(NAME identity_end_to_end
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/identity_test.py $<TARGET_FILE:vida> ${CMAKE_SOURCE_DIR})
set_tests_properties(identity_end_to_end PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# Fault injection: kills, frozen workers, network namespaces, disk faults. Needs root
# (namespaces, a loop-mounted file system); prints the table of docs/reliability.md.
add_test(NAME fault_injection
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fault_test.py $<TARGET_FILE:vida> ${CMAKE_SOURCE_DIR})
set_tests_properties(fault_injection PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE
  ENVIRONMENT "VIDA_TEST_WORKER=$<TARGET_FILE:vida_test_worker>")

# The report and the live page in headless Chromium (Debian's chromium, playwright-core from npm);
# with ../shared it runs the paper's campaign too (smaller grids), hence the longer timeout.
add_test(NAME report_in_chromium
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/report_test.sh $<TARGET_FILE:vida> ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(report_in_chromium PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE
  ENVIRONMENT "VIDA_SHARED_DIR=${VIDA_SHARED_DIR}")

# `cmake --install` into a temporary prefix; the installed vida on PATH (--help, a simulation).
add_test(NAME install_tree
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(install_tree PROPERTIES TIMEOUT 300)

# deploy/systemd units through systemd-analyze verify.
add_test(NAME systemd_units
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/systemd_test.sh $<TARGET_FILE:vida> ${CMAKE_SOURCE_DIR})
set_tests_properties(systemd_units PROPERTIES TIMEOUT 120)

# A one-node Slurm cluster on loopback running deploy/slurm (needs root, slurmctld, slurmd, munge).
add_test(NAME slurm_one_node
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh $<TARGET_FILE:vida> ${CMAKE_SOURCE_DIR})
set_tests_properties(slurm_one_node PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)

# Two Slurm nodes (two slurmd, each in its own network and UTS namespace, a bridge between them):
# a campaign across both, KEYS made by the script, VIDA_ENV, the job array (needs root).
add_test(NAME slurm_two_nodes
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm_two_node_test.sh $<TARGET_FILE:vida> ${CMAKE_SOURCE_DIR})
set_tests_properties(slurm_two_nodes PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)

# `vida status --http` with and without --http-token: 401 without the token, the refusals.
add_test(NAME http_token
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/http_token_test.py $<TARGET_FILE:vida> ${CMAKE_SOURCE_DIR})
set_tests_properties(http_token PROPERTIES TIMEOUT 300)

# Hostile peers: forged results and failures, hoarded credit, out-of-range values, a
# flood from a peer that never reads, idle connections before the CURVE handshake.
add_test(NAME attack_hostile_peers
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/attack_test.py $<TARGET_FILE:vida> ${CMAKE_SOURCE_DIR})
set_tests_properties(attack_hostile_peers PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# No single peer can stall, drain or wreck a campaign: a 4096-thread hoarder, a peer failing
# every job, made-up results caught by verification, --retry-failed (docs/reliability.md).
add_test(NAME trust_hostile_peers
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/trust_test.py $<TARGET_FILE:vida> ${CMAKE_SOURCE_DIR})
set_tests_properties(trust_hostile_peers PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# Admission and bounded peers: idle connections beside an allowed worker, 200 workers with one
# key on one host, names of megabytes with status readers in a loop, 20 messages that never end.
add_test(NAME admission
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/admission_test.py $<TARGET_FILE:vida> ${CMAKE_SOURCE_DIR})
set_tests_properties(admission PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# No SQL text outside store/: fails naming file:line of each statement.
add_test(NAME sql_outside_store
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/sql_outside_store_test.py ${CMAKE_SOURCE_DIR})
set_tests_properties(sql_outside_store PROPERTIES TIMEOUT 120)

# Every example of README.md and docs/guide.md runs against a small campaign; blocks that cannot
# run here are marked in the page and counted.
add_test(NAME docs_examples
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs_examples_test.py $<TARGET_FILE:vida> ${CMAKE_SOURCE_DIR})
set_tests_properties(docs_examples PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE SKIP_RETURN_CODE 77
  ENVIRONMENT "VIDA_SHARED_DIR=${VIDA_SHARED_DIR}")

# The config history, the latest config used by the stages, a changed model refused, the unit
# warnings, --bind HOST:PORT and a port in use, through the CLI.
add_test(NAME ux_cli
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/ux_cli_test.py $<TARGET_FILE:vida> ${CMAKE_SOURCE_DIR})
set_tests_properties(ux_cli PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)

# The C++ sources match .clang-format (scripts/format.sh formats them).
add_test(NAME clang_format COMMAND ${CMAKE_SOURCE_DIR}/scripts/format.sh --check)
set_tests_properties(clang_format PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# The paper set: configs/paper.yaml on its 12 records, to the Pareto grid with a
# validation stage: no negative count in pareto_grid, validation Q² stored for each output.
add_test(NAME paper_set
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/paper_set_test.py $<TARGET_FILE:vida> ${CMAKE_SOURCE_DIR})
set_tests_properties(paper_set PROPERTIES TIMEOUT 1500 SKIP_RETURN_CODE 77
  ENVIRONMENT "VIDA_SHARED_DIR=${VIDA_SHARED_DIR}")
# docs/paper-comparison.md: a verdict and a reason in every row, the generator's marker, and the
# rows of a --quick run of scripts/reproduce-paper.sh (2 records, a few seconds).
add_test(NAME paper_comparison
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/paper_comparison_test.py $<TARGET_FILE:vida> ${CMAKE_SOURCE_DIR})
set_tests_properties(paper_comparison PROPERTIES TIMEOUT 900
  ENVIRONMENT "VIDA_SHARED_DIR=${VIDA_SHARED_DIR}")

# The Python module vida (docs/python.md): pytest (Debian's) on the module of this build tree.
if(VIDA_PYTHON_MODULE)
  set(VIDA_PYTEST_ENV
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python"
    "VIDA_EXE=$<TARGET_FILE:vida>"
    "VIDA_SOURCE_DIR=${CMAKE_SOURCE_DIR}"
    "VIDA_SHARED_DIR=${VIDA_SHARED_DIR}")
  foreach(t python_module python_docs figures variants)
    add_test(NAME ${t}
      COMMAND ${Python3_EXECUTABLE} -m pytest -q -rs -p no:cacheprovider
        ${CMAKE_CURRENT_SOURCE_DIR}/${t}_test.py)
    set_tests_properties(${t} PROPERTIES ENVIRONMENT "${VIDA_PYTEST_ENV}" TIMEOUT 300)
  endforeach()
  # Its one test reads the shared records: skipped (pytest's reason printed) without them.
  set_tests_properties(python_docs PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED \\[1\\]")
  # `cmake --install --component python` into a temporary prefix: the module imports from
  # there and works.
  add_test(NAME python_install
    COMMAND ${CMAKE_COMMAND} -E env "VIDA_SOURCE_DIR=${CMAKE_SOURCE_DIR}"
      sh ${CMAKE_CURRENT_SOURCE_DIR}/python_install_test.sh ${CMAKE_BINARY_DIR} ${Python3_EXECUTABLE})
  set_tests_properties(python_install PROPERTIES TIMEOUT 300)
endif()

# `vida run --http` and `vida scheduler --http` on a campaign that cannot start: 60 runs, each
# exits 2 (a stop of the status page before its listener ran was lost: the process hung).
add_test(NAME http_error_path
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/http_error_path_test.py $<TARGET_FILE:vida> ${CMAKE_SOURCE_DIR})
set_tests_properties(http_error_path PROPERTIES TIMEOUT 120)

# `vida export -o` onto the database (any spelling, a hard link or a symlink to it), another
# SQLite file, a folder or /dev/stdout: exit 2, the database unchanged; a symlink at -o replaced
# by the export, its target untouched.
add_test(NAME export_output
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/export_output_test.py $<TARGET_FILE:vida> ${CMAKE_SOURCE_DIR})
set_tests_properties(export_output PROPERTIES TIMEOUT 120)

# `vida check` refuses what `vida run` could not do, and `vida run` and `vida scheduler` refuse it
# the same way: a 101^3 simulated front over 20 records (it died of std::bad_alloc), a
# 9,000,000-sample record (its RECORD message beyond 64 MiB); out of memory said as such.
add_test(NAME check_bounds
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_bounds_test.py $<TARGET_FILE:vida> ${CMAKE_SOURCE_DIR})
set_tests_properties(check_bounds PROPERTIES TIMEOUT 300)

# Every test has a timeout: each add_test here and elsewhere a TIMEOUT property, each
# gtest_discover_tests one for what it finds, each subprocess of a Python test a timeout.
add_test(NAME test_timeouts
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_timeouts_test.py ${CMAKE_SOURCE_DIR})
set_tests_properties(test_timeouts PROPERTIES TIMEOUT 60)
