# Each target: fuzz_<name>.cpp defines LLVMFuzzerTestOneInput. Seeds in corpus/<name>/,
# crashes kept as regressions in regressions/<name>/ (replayed by every ctest run).
# Every build has fuzz_<name>_replay (fuzz_regression_main.cpp as main, no libFuzzer) and
# its FuzzReplay.<name> test; with -DARMD_FUZZ=ON (clang) also the libFuzzer binary
# fuzz_<name>, so that one instrumented build (tools/sanitize.sh, build-san/) serves both
# the sanitizer tests and the fuzzing. Only fuzz_<name> links libFuzzer (-fsanitize=fuzzer,
# which brings its main); everything else is compiled with -fsanitize=fuzzer-no-link and
# links without it.
set(ARMD_FUZZ_TARGETS config learned_params force_csv command_line)
if(TARGET armd_mujoco)
  list(APPEND ARMD_FUZZ_TARGETS mjcf)  # the MJCF reader (issue 18)
endif()
foreach(name IN LISTS ARMD_FUZZ_TARGETS)
  set(targets fuzz_${name}_replay)
  add_executable(fuzz_${name}_replay fuzz_${name}.cpp fuzz_regression_main.cpp)
  if(ARMD_FUZZ)
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    list(APPEND targets fuzz_${name})
  endif()
  foreach(target IN LISTS targets)
    target_link_libraries(${target} PRIVATE armd_sim)
    if(name STREQUAL "mjcf")
      target_link_libraries(${target} PRIVATE armd_mujoco)
    endif()
    target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/drivers)
  endforeach()
  file(GLOB inputs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}/*
       ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name}/*)
  if(inputs)
    add_test(NAME FuzzReplay.${name} COMMAND fuzz_${name}_replay ${inputs})
    set_tests_properties(FuzzReplay.${name} PROPERTIES TIMEOUT 120)  # a regression that hangs fails, not blocks
  endif()
endforeach()
