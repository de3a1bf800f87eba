#!/usr/bin/env bash
# The unit and integration tests once more with AddressSanitizer and UndefinedBehavior-
# Sanitizer (GCC) in build-asan/ (issue 11). The malloc-counting tests and the TSan test
# are left out: they cannot share a process with ASan. The MuJoCo tests are left to the
# normal build (an uninstrumented library, and minutes of simulation under ASan).
set -euo pipefail
cd "$(dirname "$0")/.."
launcher=()
command -v ccache > /dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DARMD_SANITIZE=address,undefined \
  -DARMD_BUILD_BENCH=OFF "${launcher[@]}" > /dev/null
targets=(armd armd_core_tests armd_runtime_tests fuzz_config_replay fuzz_learned_params_replay
         fuzz_force_csv_replay fuzz_command_line_replay)
[ -f build-asan/tests/comedi/CTestTestfile.cmake ] && targets+=(armd_comedi_tests armd_comedi_reallib_tests)
cmake --build build-asan -j "$(nproc)" --target "${targets[@]}"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j "$(nproc)" \
  -E 'FuzzReplay.mjcf|SpscQueueUnderThreadSanitizer|AllocationCounter|AllocatesNothing|WithoutAllocation|NoAllocation|armd_alloc_tests_NOT_BUILT|armd_comedi_alloc_tests_NOT_BUILT|armd_mujoco_tests_NOT_BUILT'
