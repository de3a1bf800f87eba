# docs/log_formats.md against what this build's armd writes (issue 21, item 2): short
# simulated runs of each kind (training, validation, estimation, compliance, wall,
# collision, the real-time daemon, a deadline stop with fault_ring.csv); every CSV header
# and every summary.json key compared both ways with the document's tables. About 15 s.
# Not in the sanitizer build (build-san): the formats are the same there, and nine runs at
# ~15x the Release cost would add minutes to tools/sanitize.sh for nothing it checks.
if(ARMD_SANITIZE)
  return()
endif()
add_test(NAME LogFormat.Headers
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_log_formats.py $<TARGET_FILE:armd> ${PROJECT_SOURCE_DIR})
set_tests_properties(LogFormat.Headers PROPERTIES TIMEOUT 180)
