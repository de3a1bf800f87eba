find_package(GTest REQUIRED)
include(GoogleTest)

# A test named KnownMiss_* asserts a must that armd misses today, with the number in the
# README: it is labelled known_miss and left out of the pass/fail set (tools/test.sh runs
# `ctest -LE known_miss`, then the known misses, shown but not gating). A sibling test holds
# today's number so it cannot get worse. Same arguments as gtest_discover_tests.
function(armd_discover_tests target)
  gtest_discover_tests(${target} TEST_FILTER "-*.KnownMiss_*" ${ARGN})
  gtest_discover_tests(${target} TEST_FILTER "*.KnownMiss_*" TEST_LIST ${target}_KNOWN_MISSES ${ARGN} LABELS known_miss)
endfunction()

# Core tests link core + GTest only: a stray include of spdlog or yaml-cpp in core fails here.
add_executable(armd_core_tests
  core/test_arm_model.cpp
  core/test_kinematics.cpp
  core/test_rbf_network.cpp
  core/test_adaptive_controller.cpp
  core/test_trajectory.cpp
  core/test_excitation.cpp
  core/test_sensing.cpp
  core/test_elliptic_filter.cpp
  core/test_force_estimation.cpp
  core/test_admittance.cpp
  core/test_collision_detector.cpp
  core/test_control_law.cpp
  core/test_torque_scale.cpp
)
target_link_libraries(armd_core_tests PRIVATE armd_core GTest::gtest GTest::gtest_main)
target_compile_definitions(armd_core_tests PRIVATE ARMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(armd_core_tests DISCOVERY_TIMEOUT 60)

# Offline identification (armd identify): links armd_identify (core + dynamic Eigen) + GTest.
add_executable(armd_identify_tests identify/test_identification.cpp)
target_link_libraries(armd_identify_tests PRIVATE armd_identify GTest::gtest GTest::gtest_main)
gtest_discover_tests(armd_identify_tests DISCOVERY_TIMEOUT 60)

add_executable(armd_runtime_tests
  runtime/test_config.cpp
  runtime/test_config_composition.cpp
  runtime/test_config_extends.cpp
  runtime/test_rig_workflow.cpp
  runtime/test_identify.cpp
  runtime/test_learned_params.cpp
  runtime/test_spsc_queue.cpp
  runtime/test_sim_backend.cpp
  runtime/test_control_cycle.cpp
  runtime/test_cli.cpp
  runtime/test_signals.cpp
  runtime/test_training_scoring.cpp
  runtime/test_compliance_scoring.cpp
  runtime/test_command_server.cpp
  runtime/test_inputs.cpp
  runtime/test_outputs.cpp
  runtime/test_collision.cpp
  runtime/test_mode_machine.cpp
  runtime/test_arm_modes.cpp
  runtime/test_watch.cpp
  runtime/test_timing_histogram.cpp
  runtime/test_telemetry.cpp
  runtime/test_control_decimator.cpp
  runtime/test_check_is_the_run.cpp
  scoring/test_cycle_scoring.cpp
)
target_link_libraries(armd_runtime_tests PRIVATE armd_app nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
target_compile_definitions(armd_runtime_tests PRIVATE
  ARMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}" ARMD_BINARY="$<TARGET_FILE:armd>")
add_dependencies(armd_runtime_tests armd)
if(TARGET armd_comedi_real)
  target_compile_definitions(armd_runtime_tests PRIVATE ARMD_HAVE_COMEDI_BINARY)
endif()
armd_discover_tests(armd_runtime_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# Friction near zero velocity (issue 28): identify, train, then the tasks on the LuGre plant.
add_executable(armd_friction_tests runtime/test_friction_workflow.cpp)
target_link_libraries(armd_friction_tests PRIVATE armd_runtime GTest::gtest GTest::gtest_main)
target_compile_definitions(armd_friction_tests PRIVATE
  ARMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}" ARMD_BINARY="$<TARGET_FILE:armd>")
add_dependencies(armd_friction_tests armd)
armd_discover_tests(armd_friction_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)

# The simulated plant's LuGre friction (issue 28) against the 1995 paper: armd_sim + GTest.
add_executable(armd_sim_plant_tests sim/test_lugre_friction.cpp)
target_link_libraries(armd_sim_plant_tests PRIVATE armd_sim GTest::gtest GTest::gtest_main)
gtest_discover_tests(armd_sim_plant_tests DISCOVERY_TIMEOUT 60)
# The rig's training on plants/rig_like_lugre.yaml completes with finite scores (9 s wall idle, 47 s at load 10).
add_test(NAME SimPlant.RigTrainingOnLugrePlant
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/sim/test_lugre_training.py $<TARGET_FILE:armd> ${PROJECT_SOURCE_DIR})
set_tests_properties(SimPlant.RigTrainingOnLugrePlant PROPERTIES TIMEOUT 600)

# Issue 30: wake-up latency replay, the timed sim backend, the timing profiles in closed loop.
add_executable(armd_timing_tests sim/test_timing.cpp)
target_link_libraries(armd_timing_tests PRIVATE armd_app nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
target_compile_definitions(armd_timing_tests PRIVATE ARMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}" ARMD_BINARY="$<TARGET_FILE:armd>")
add_dependencies(armd_timing_tests armd)
gtest_discover_tests(armd_timing_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
# The PREEMPT_RT profile on the rig-like training and dynamic estimation, virtual time: 8
# realisations of each (tools/timing_spread.py: the arm started 0-7 nrad off home, the
# latencies drawn with seeds 1-8; one pair cannot tell the profile from the realisation)
# checked twice on the means: the issue's must (a known miss: the dynamic estimation's
# RMS z moves by 14.6 % of its margin, within its spread, README) and what holds today
# (training within 10 % of every margin, every realisation's estimation held to its numbers).
add_test(NAME TimingProfiles.RigLikePreemptRtRuns
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/timing_spread.py --armd $<TARGET_FILE:armd>
          --out ${CMAKE_CURRENT_BINARY_DIR}/timing_spread_ci --n 8 --jobs 2
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(TimingProfiles.RigLikePreemptRtRuns PROPERTIES TIMEOUT 3000 FIXTURES_SETUP timing_rig_like)
add_test(NAME TimingProfiles.RigLikePreemptRtHoldsTrainingAndTodaysEstimation
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/sim/check_timing_profiles.py
          ${CMAKE_CURRENT_BINARY_DIR}/timing_spread_ci/spread.json hold)
set_tests_properties(TimingProfiles.RigLikePreemptRtHoldsTrainingAndTodaysEstimation PROPERTIES
  FIXTURES_REQUIRED timing_rig_like)
add_test(NAME TimingProfiles.KnownMiss_RigLikePreemptRtMovesNoMustBeyond10PctOfItsMargin
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/sim/check_timing_profiles.py
          ${CMAKE_CURRENT_BINARY_DIR}/timing_spread_ci/spread.json must)
set_tests_properties(TimingProfiles.KnownMiss_RigLikePreemptRtMovesNoMustBeyond10PctOfItsMargin PROPERTIES
  FIXTURES_REQUIRED timing_rig_like LABELS known_miss)

# Counts heap allocations per thread by interposing malloc/free for this binary only.
add_executable(armd_alloc_tests runtime/alloc_counter.cpp runtime/test_no_allocation.cpp runtime/test_realtime.cpp)
target_link_libraries(armd_alloc_tests PRIVATE armd_app GTest::gtest GTest::gtest_main ${CMAKE_DL_LIBS})
target_compile_definitions(armd_alloc_tests PRIVATE ARMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(armd_alloc_tests DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE)

# The SPSC queue tests once more under ThreadSanitizer (header-only queue, own binary).
add_executable(armd_queue_tsan_tests runtime/test_spsc_queue.cpp)
target_include_directories(armd_queue_tsan_tests PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(armd_queue_tsan_tests PRIVATE Eigen3::Eigen GTest::gtest GTest::gtest_main Threads::Threads)
target_compile_options(armd_queue_tsan_tests PRIVATE -fsanitize=thread -O1 -g)
target_link_options(armd_queue_tsan_tests PRIVATE -fsanitize=thread)
add_test(NAME SpscQueueUnderThreadSanitizer COMMAND armd_queue_tsan_tests)
set_tests_properties(SpscQueueUnderThreadSanitizer PROPERTIES ENVIRONMENT "TSAN_OPTIONS=halt_on_error=1")

if(ARMD_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_executable(armd_bench bench/bench_cycle.cpp)
  target_link_libraries(armd_bench PRIVATE armd_app benchmark::benchmark)
  target_compile_definitions(armd_bench PRIVATE ARMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(TARGET armd_mujoco)
    target_compile_definitions(armd_bench PRIVATE ARMD_BENCH_MUJOCO)
  endif()
  # The whole 600 s training run: armd against its plant and controller alone (issue 20).
  add_executable(armd_bench_training_run bench/bench_training_run.cpp)
  target_link_libraries(armd_bench_training_run PRIVATE armd_app benchmark::benchmark)
  target_compile_definitions(armd_bench_training_run PRIVATE ARMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # Telemetry's cost to the control thread (issue 21): sim_realtime in real time with
  # telemetry off and on at 100 Hz, interleaved; wake-up p50/p99/max per run and their
  # spread. A number to read, not a CTest timing assertion (tests/bench/bench_telemetry.py).
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_FOUND)
    add_custom_target(armd_bench_telemetry
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/bench/bench_telemetry.py --armd $<TARGET_FILE:armd>
              --source ${PROJECT_SOURCE_DIR}
      DEPENDS armd USES_TERMINAL)
  endif()
endif()

if(ARMD_WITH_COMEDI AND EXISTS ${PROJECT_SOURCE_DIR}/tests/comedi/CMakeLists.txt)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/comedi ${CMAKE_CURRENT_BINARY_DIR}/comedi)
endif()

# The MuJoCo plant (issue 12): armd's model against MuJoCo's, the backend, when built.
if(TARGET armd_mujoco)
  add_executable(armd_mujoco_tests mujoco/test_mujoco_model.cpp mujoco/test_mujoco_backend.cpp
    mujoco/test_mujoco_cli.cpp)
  target_link_libraries(armd_mujoco_tests PRIVATE armd_app GTest::gtest GTest::gtest_main)
  target_compile_definitions(armd_mujoco_tests PRIVATE
    ARMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}" ARMD_BINARY="$<TARGET_FILE:armd>")
  add_dependencies(armd_mujoco_tests armd)
  armd_discover_tests(armd_mujoco_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
  target_sources(armd_alloc_tests PRIVATE mujoco/test_mujoco_no_allocation.cpp)
  target_include_directories(armd_alloc_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/runtime)
endif()

# Fuzz targets (issue 11): libFuzzer binaries with -DARMD_FUZZ=ON (clang), and in every
# build a replay of their seed corpus and kept crashes as regression tests.
add_subdirectory(fuzz)
add_subdirectory(sweep)
add_subdirectory(report)
add_subdirectory(logformat)
add_subdirectory(reader)
add_subdirectory(docs)
add_subdirectory(watch)
add_subdirectory(tools)
