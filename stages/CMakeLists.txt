# vida_stages: the analysis chain after a campaign (surrogate, validation, refinement, fronts,
# IDA, fragility). Above the queue (scheduler/) and the store; below the command line.
add_library(vida_stages
  stage_points.cc
  stage_plan.cc
  pipeline.cc
  surrogate.cc
  validation.cc
  refinement.cc
  pareto.cc
  direct_front.cc
  ida.cc
  fragility.cc
  robustness.cc
)
target_include_directories(vida_stages PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(vida_stages PUBLIC vida_scheduler vida_store vida_config vida_engine)
vida_pch(vida_stages SERVICES)

if(VIDA_BUILD_TESTS)
  # On campaign databases in memory (stages/testing/stage_fixture.h); the plan on fake stores.
  add_executable(vida_stages_tests
    surrogate_test.cc
    fragility_test.cc
    direct_front_test.cc
    validation_test.cc
    stage_plan_test.cc
    pipeline_test.cc
    robustness_test.cc
  )
  target_link_libraries(vida_stages_tests PRIVATE vida_stages GTest::gtest_main)
  gtest_discover_tests(vida_stages_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endif()
