# vida_engine: pure numerics. Links Eigen and the standard library, nothing else (LBFGSpp,
# used by the likelihood fits, is a header-only Eigen library).
add_library(vida_engine
  model/structure.cc
  motion/record.cc
  motion/spectrum.cc
  motion/intensity.cc
  motion/target_spectrum.cc
  motion/synthetic.cc
  motion/hazard.cc
  motion/selection.cc
  dynamics/oscillator.cc
  dynamics/impact_law.cc
  dynamics/demands.cc
  dynamics/mode_sets.cc
  dynamics/modal_step.cc
  dynamics/transition_table.cc
  dynamics/event_location.cc
  dynamics/exact_run.cc
  dynamics/exact_events.cc
  dynamics/exact_integrator.cc
  dynamics/newmark_integrator.cc
  dynamics/integrator_registry.cc
  dynamics/simulate.cc
  design/design.cc
  surrogate/kriging.cc
  surrogate/transform.cc
  analysis/pareto.cc
  analysis/fragility.cc
  analysis/ida.cc
  analysis/risk.cc
  waves/dispersion.cc
  waves/frf.cc
  chaos/chaos.cc
)
target_include_directories(vida_engine PUBLIC ${CMAKE_SOURCE_DIR})
find_package(Threads REQUIRED)
target_link_libraries(vida_engine PUBLIC Eigen3::Eigen Threads::Threads)
vida_pch(vida_engine ENGINE)
target_compile_definitions(vida_engine PUBLIC EIGEN_MPL2_ONLY)

if(VIDA_BUILD_TESTS)
  set(engine_tests
    model/structure_test.cc
    motion/spectrum_test.cc
    motion/intensity_test.cc
    motion/synthetic_test.cc
    motion/selection_test.cc
    dynamics/oscillator_test.cc
    dynamics/transition_table_test.cc
    dynamics/exact_integrator_test.cc
    dynamics/modal_step_test.cc
    dynamics/newmark_integrator_test.cc
    dynamics/impact_law_test.cc
    dynamics/integrator_registry_test.cc
    dynamics/bumpers_test.cc
    dynamics/demands_test.cc
    design/design_test.cc
    surrogate/kriging_test.cc
    surrogate/stochastic_kriging_test.cc
    surrogate/transform_test.cc
    analysis/pareto_test.cc
    analysis/fragility_test.cc
    analysis/ida_test.cc
    analysis/risk_test.cc
    waves/dispersion_test.cc
    waves/frf_test.cc
    chaos/chaos_test.cc
    common/expected_test.cc
  )
  # Models, records and brute-force references shared by the tests.
  add_library(vida_engine_testing testing/test_models.cc testing/brute_force.cc
              testing/naive_flip.cc)
  target_link_libraries(vida_engine_testing PUBLIC vida_engine)
  target_compile_definitions(vida_engine_testing PRIVATE VIDA_SHARED_DIR="${VIDA_SHARED_DIR}")
  add_executable(vida_engine_tests ${engine_tests})
  target_link_libraries(vida_engine_tests PRIVATE vida_engine_testing GTest::gtest_main)
  gtest_discover_tests(vida_engine_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endif()
