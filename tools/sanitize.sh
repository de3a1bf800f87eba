#!/usr/bin/env bash
# The unit and integration tests once more under AddressSanitizer and UndefinedBehavior-
# Sanitizer (issues 11 and 20), from the one instrumented clang build in build-san/
# (tools/san_build.sh), which also holds the libFuzzer targets that tools/fuzz.sh runs.
# Every test binary there is compiled with -fsanitize=fuzzer-no-link and links without
# libFuzzer; the fuzz-corpus replays (FuzzReplay.*) run under the sanitizers too.
#
# Left out, as before the builds were merged:
# - the malloc-counting tests (AllocationCounter, *AllocatesNothing, *WithoutAllocation,
#   NoAllocation; armd_alloc_tests, armd_comedi_alloc_tests): they interpose malloc, and
#   ASan owns it in the same process;
# - SpscQueueUnderThreadSanitizer: TSan cannot share a process with ASan;
# - the MuJoCo tests (armd_mujoco_tests, FuzzReplay.mjcf): an uninstrumented library and
#   minutes of simulation under ASan; the normal build runs them, and tools/fuzz.sh fuzzes
#   the MJCF reader (its corpus and regressions included) with ASan and UBSan.
# Left out since issue 20 (the normal build runs them all; here they would repeat minutes
# of simulated training through code paths the shorter tests already cover):
# - RigWorkflow.*: the rig's workflow, ten 600 s trainings and task runs on the rig-like
#   plant, each the same cycle the Cli*/ControlCycle/SimBackend tests run for seconds;
# - SimCollision.AgainstAWall*, .ACollisionInsideAReversalWindow*, .NoFalseDetection*: ten
#   more 600 s trainings with tracking (config/sim_collision.yaml with another push, push
#   time, a wall or no push; sim_train, sim_estimate_dynamic), through the code that
#   SimCollision.TheImpactIsCaught... (kept: all three reactions) and the Cli* tests run
#   here; the wall's plant code runs here in CliCompliance.WallSettles...;
# - Sweep.*: tools/armd-sweep's local and Slurm runs (a Python driver of whole trainings).
# (<binary>_NOT_BUILT: the placeholder test CTest adds for a test binary not built here.)
#
#   tools/sanitize.sh [extra ctest arguments, e.g. -R Config]
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/san_build.sh tests
exclude='FuzzReplay\.mjcf|SpscQueueUnderThreadSanitizer|AllocationCounter|AllocatesNothing|WithoutAllocation|NoAllocation'
exclude+='|armd_alloc_tests_NOT_BUILT|armd_comedi_alloc_tests_NOT_BUILT|armd_mujoco_tests_NOT_BUILT'
exclude+='|^RigWorkflow\.|^SimCollision\.(AgainstAWall|ACollisionInsideAReversalWindow|NoFalseDetection)|^Sweep\.'
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-san --output-on-failure -j "$(nproc)" -E "$exclude" "$@"
