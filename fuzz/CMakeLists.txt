# Fuzz targets. With VIDA_FUZZ=ON (clang): libFuzzer executables fuzz_decode, fuzz_campaign,
# fuzz_records, instrumented with ASan and UBSan (UBSan aborts): scripts/fuzz_ci.sh runs them
# deterministically in CI, scripts/fuzz.sh for exploration. In every other build: fuzz_*_replay,
# which ctest (fuzz_*_regressions) runs over the seed corpus and the kept crash inputs.
set(fuzz_targets fuzz_decode fuzz_campaign fuzz_records)
set(fuzz_libs_fuzz_decode vida_proto)
set(fuzz_libs_fuzz_campaign vida_config)
set(fuzz_libs_fuzz_records vida_config)
foreach(t ${fuzz_targets})
  if(VIDA_FUZZ)
    add_executable(${t} ${t}.cc)
    target_link_libraries(${t} PRIVATE ${fuzz_libs_${t}})
    target_link_options(${t} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${t}_replay ${t}.cc replay_main.cc)
    target_link_libraries(${t}_replay PRIVATE ${fuzz_libs_${t}})
    if(VIDA_BUILD_TESTS)
      add_test(NAME ${t}_regressions
        COMMAND ${t}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
      set_tests_properties(${t}_regressions PROPERTIES TIMEOUT 300)
    endif()
  endif()
endforeach()
