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
# Left out since issue 20 (the normal build runs them all). Under ASan + UBSan with the
# fuzzer coverage of this build a simulated second costs about 15 times the Release one, and
# a 600 s training runs the same allocation-free cycle 1.8 million times: a bad access or
# undefined operation shows in its first seconds. So one full training through the whole
# program stays (Cli.TrainingOnTheSimulatedArm...: config, cycle, logger-side scoring,
# outputs, learned parameters), with the short runs of estimation from a force CSV
# (CliForce.ForceProfileCsv...), compliance (OperatorCommands.HoldDuringACompliantPush...),
# dither, deadlines, faults, collision and recover (CollisionRecover.AfterRecover...) and
# every unit test; the tests that repeat whole trainings with other settings are left out:
# - RigWorkflow.*: ten 600 s trainings and task runs on the rig-like plant per case;
# - SimCollision.*, CollisionRecover.NothingReArms...: 600 s trainings then (4-9) tracking,
#   with each reaction, wall, push time or none;
# - CliForce.{Stationary,Dynamic}Estimate..., CliCompliance.*, GatedTraining.*,
#   CliOutputs.SaveParamsIsNeverOk..., Cli.ThesisTrajectory..., Cli.VirtualClockRuns...,
#   ComediTraining.Converges...: a training (or two) before the task each checks;
# - Sweep.*: tools/armd-sweep's local and Slurm runs (a Python driver of whole trainings);
# - IdentifyMustShow.*: a 600 s training logged at 1 kHz on each plant before the fit
#   (issue 21); armd identify itself runs here on a short run (IdentifyInputs.*) and its
#   math in the unit tests;
# - Report.*: tools/armd-report on a short run of each kind, MuJoCo's included, and the
#   pages in headless Chromium (issue 21): Python and the browser, over the armd runs the
#   normal build already checks (LogFormat.Headers is not even registered here);
# - CliRig.WithoutTheHardwareTrain...: a wall-clock bound (refused within 1 s) for the
#   Release binary; the instrumented armd's start-up takes 2.2 s on a loaded machine. The
#   real libcomedi's failure path runs here in armd_comedi_reallib_tests.
# - TimingProfiles.RigLike*: tools/timing_spread.py's 16 rig-like trainings and dynamic
#   estimations, with and without the PREEMPT_RT profile (issue 30); the replay itself runs
#   here in armd_timing_tests' short virtual runs (TimingProfiles.APreemptRtReplay... and the others).
# (<binary>_NOT_BUILT: the placeholder test CTest adds for a test binary not built here.)
#
#   tools/sanitize.sh [extra ctest arguments, e.g. -R Config]
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/san_build.sh tests
exclude='FuzzReplay\.mjcf|SpscQueueUnderThreadSanitizer|AllocationCounter|AllocatesNothing|WithoutAllocation|NoAllocation'
exclude+='|armd_alloc_tests_NOT_BUILT|armd_comedi_alloc_tests_NOT_BUILT|armd_mujoco_tests_NOT_BUILT|armd_friction_tests_NOT_BUILT'
exclude+='|^RigWorkflow\.|^SimCollision\.|^CollisionRecover\.NothingReArms|^CliForce\.(Stationary|Dynamic)Estimate'
exclude+='|^CliCompliance\.|^GatedTraining\.|^CliOutputs\.SaveParamsIsNeverOk|^Cli\.ThesisTrajectory|^Cli\.VirtualClockRuns'
exclude+='|^ComediTraining\.Converges|^Sweep\.|^Report\.|^IdentifyMustShow\.|^CliRig\.WithoutTheHardwareTrain'
exclude+='|^TimingProfiles\.RigLike|^TimingProfiles\.KnownMiss_RigLike'
exclude+='|^FrictionWorkflow\.'  # identify, then whole trainings (armd_friction_tests, not built here)
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-san --output-on-failure -j "$(nproc)" -E "$exclude" -LE known_miss "$@"
