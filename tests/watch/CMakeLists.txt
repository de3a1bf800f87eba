# armd ctl watch (issue 21), driven in tmux against config/sim_realtime.yaml: the screen,
# read back twice, shows values that change. Needs the Debian package tmux (tools/test.sh
# installs it); SKIP (77) without it, except under CI=true, where that is a failure.
add_test(NAME Watch.Tmux
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_ctl_watch_tmux.sh $<TARGET_FILE:armd> ${PROJECT_SOURCE_DIR})
# RUN_SERIAL: a real-time paced run; the wake-up numbers on the screen are its own.
set_tests_properties(Watch.Tmux PROPERTIES TIMEOUT 90 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
