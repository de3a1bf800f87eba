# Each target: fuzz_<name>.cpp defines LLVMFuzzerTestOneInput. Seeds in corpus/<name>/,
# crashes kept as regressions in regressions/<name>/ (replayed by every ctest run).
set(ARMD_FUZZ_TARGETS config learned_params force_csv command_line)
foreach(name IN LISTS ARMD_FUZZ_TARGETS)
  if(ARMD_FUZZ)
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    set(target fuzz_${name})
  else()
    add_executable(fuzz_${name}_replay fuzz_${name}.cpp fuzz_regression_main.cpp)
    set(target fuzz_${name}_replay)
  endif()
  target_link_libraries(${target} PRIVATE armd_sim)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/drivers)
  file(GLOB inputs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}/*
       ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name}/*)
  if(NOT ARMD_FUZZ AND inputs)
    add_test(NAME FuzzReplay.${name} COMMAND fuzz_${name}_replay ${inputs})
    set_tests_properties(FuzzReplay.${name} PROPERTIES TIMEOUT 120)  # a regression that hangs fails, not blocks
  endif()
endforeach()
