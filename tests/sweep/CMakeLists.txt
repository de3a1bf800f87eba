# tools/armd-sweep (issue 20), run against this build's armd: locally (key checks before any
# run, grid/samples expansion, two full trainings collected, skip on re-run; issue 31 item 4:
# a 1500-run grid as arrays below MaxArraySize, the lock, keep: summary, a SIGKILLed run
# named by index) and through a real single-node Slurm started by the test (SKIP, exit 77,
# where Slurm cannot start; it needs the Debian packages slurm-wlm and munge, and root).
add_test(NAME Sweep.Local
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_sweep_local.py $<TARGET_FILE:armd> ${PROJECT_SOURCE_DIR})
# 26 s before issue 31 item 4's four cases, about 60 s with them at load average 14 on 2 cores.
set_tests_properties(Sweep.Local PROPERTIES TIMEOUT 240)
add_test(NAME Sweep.Slurm
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_sweep_slurm.sh $<TARGET_FILE:armd> ${PROJECT_SOURCE_DIR})
# RUN_SERIAL: the test starts its own slurmctld and slurmd.
set_tests_properties(Sweep.Slurm PROPERTIES TIMEOUT 180 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
