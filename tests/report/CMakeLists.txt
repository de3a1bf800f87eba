# tools/armd-report (issue 21 item 1) on a short simulated run of each kind: every expected
# figure embedded with its lines inside the axes, the targets' exit code, --targets,
# --compare, missing inputs, the plot scripts; report.html opened in headless Chromium (no
# missing image, more than one colour in each figure's box). Needs Debian's chromium and
# python3-pil (tools/test.sh installs them); without them the test fails.
add_test(NAME Report.EachKind
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_report.py $<TARGET_FILE:armd> ${PROJECT_SOURCE_DIR})
# ~65-85 s of CPU: 82 s wall on the 2-core VM at load 4, 193 s at load 6-8 (other sessions).
# RUN_SERIAL: its bursts (armd runs, matplotlib, a multi-process Chromium) take both cores,
# and the real-time tests beside it (CliDeadline, CliRealtime, RealtimeLoop, TelemetryStream)
# judge wake-ups on the wall clock.
set_tests_properties(Report.EachKind PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
