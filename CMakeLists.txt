cmake_minimum_required(VERSION 3.20)
project(armd VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ARMD_BUILD_TESTS "Build the unit and integration tests" ON)
option(ARMD_BUILD_BENCH "Build the Google Benchmark binary" ON)
set(ARMD_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. address,undefined or thread")
option(ARMD_FUZZ "Build the libFuzzer targets (clang; tests/fuzz, issue 11)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
if(ARMD_SANITIZE)
  add_compile_options(-fsanitize=${ARMD_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${ARMD_SANITIZE})
endif()
if(ARMD_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)  # coverage for libFuzzer in every library
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 2.1 REQUIRED)

# --- core: pure, allocation-free math. Links Eigen only. ---------------------
add_library(armd_core STATIC
  src/core/arm_model.cpp
  src/core/kinematics.cpp
  src/core/rbf_network.cpp
  src/core/hinge_friction.cpp
  src/core/adaptive_controller.cpp
  src/core/trajectory.cpp
  src/core/excitation.cpp
  src/core/joint_state_estimator.cpp
  src/core/drive_conversion.cpp
  src/core/counter_unwrap.cpp
  src/core/sos_filter.cpp
  src/core/elliptic_design.cpp
  src/core/force_estimation.cpp
  src/core/collision_detector.cpp
  src/core/control_law.cpp
  src/core/fts_processing.cpp
  src/core/admittance.cpp
  src/core/pitch_roll_bodies.cpp
  src/core/torque_scale.cpp
)
target_include_directories(armd_core PUBLIC include)
target_link_libraries(armd_core PUBLIC Eigen3::Eigen)
target_compile_definitions(armd_core PUBLIC EIGEN_MPL2_ONLY)

# --- runtime: config, HAL interface, cycle, runner, outputs. -----------------
add_library(armd_runtime STATIC
  src/runtime/config.cpp
  src/runtime/yaml_reader.cpp
  src/runtime/config_extends.cpp
  src/runtime/learned_params.cpp
  src/runtime/control_cycle.cpp
  src/runtime/mode_machine.cpp
  src/runtime/outputs.cpp
  src/runtime/control_decimator.cpp
  src/runtime/timing_histogram.cpp
  src/runtime/plan_report.cpp
  src/runtime/realtime_loop.cpp
  src/runtime/command_server.cpp
  src/runtime/input_file.cpp
  src/runtime/sha256.cpp
  src/runtime/log_dir.cpp
  src/runtime/flight_recorder.cpp
  src/runtime/telemetry.cpp
)
target_include_directories(armd_runtime PUBLIC include)
target_link_libraries(armd_runtime PUBLIC armd_core yaml-cpp spdlog::spdlog Threads::Threads)
target_compile_definitions(armd_runtime PUBLIC ARMD_VERSION="${PROJECT_VERSION}")

# Scoring (issue 20): what a run achieved, computed on the logger side from the records
# the cycle streams; never called from the control cycle.
add_library(armd_scoring STATIC
  src/scoring/cycle_scoring.cpp
  src/scoring/force_scoring.cpp
  src/scoring/compliance_scoring.cpp
  src/scoring/training_scoring.cpp
)
target_link_libraries(armd_scoring PUBLIC armd_runtime)

# Offline identification (armd identify, issue 21): filtering, differentiation, weighted
# least squares on the controller's regressor and RBF basis; dynamic Eigen, never in the cycle.
add_library(armd_identify STATIC src/identify/identification.cpp src/identify/presliding.cpp)
target_link_libraries(armd_identify PUBLIC armd_core)

# --- drivers: HAL backends. ---------------------------------------------------
add_library(armd_sim STATIC drivers/sim/plant.cpp drivers/sim/sensor_path.cpp drivers/sim/sim_backend.cpp drivers/sim/sim_config.cpp drivers/sim/external_force.cpp
  drivers/sim/wakeup_latency.cpp)
target_include_directories(armd_sim PUBLIC drivers)
target_link_libraries(armd_sim PUBLIC armd_runtime PRIVATE nlohmann_json::nlohmann_json)

# The rig's backends (Comedi DAQ, JR3): drivers/comedi, when present.
option(ARMD_WITH_COMEDI "Build the Comedi/JR3 rig backends (needs libcomedi-dev)" ON)
if(ARMD_WITH_COMEDI AND EXISTS ${PROJECT_SOURCE_DIR}/drivers/comedi/CMakeLists.txt)
  add_subdirectory(drivers/comedi)
endif()

# The MuJoCo plant (hal.backend: mujoco): drivers/mujoco, when libmujoco-dev is installed.
option(ARMD_WITH_MUJOCO "Build the MuJoCo plant backend (needs libmujoco-dev)" ON)
if(ARMD_WITH_MUJOCO)
  find_package(mujoco QUIET)
  if(mujoco_FOUND)
    add_subdirectory(drivers/mujoco)
  else()
    message(STATUS "libmujoco-dev not found: building without hal.backend mujoco")
  endif()
endif()

# --- app: the whole program behind main(), also driven by the integration tests. ---
add_library(armd_app STATIC
  src/app/app.cpp
  src/app/backends.cpp
  src/app/cli.cpp
  src/app/derived_outputs.cpp
  src/app/identify.cpp
  src/app/log_drain.cpp
  src/app/operator_commands.cpp
  src/app/rig_commands.cpp
  src/app/run_loops.cpp
  src/app/signals.cpp
  src/app/summary.cpp
  src/app/watch.cpp
)
target_include_directories(armd_app PUBLIC include drivers)
target_link_libraries(armd_app PUBLIC armd_runtime armd_scoring armd_sim armd_identify PRIVATE nlohmann_json::nlohmann_json CLI11::CLI11)
if(TARGET armd_comedi_real)
  target_link_libraries(armd_app PUBLIC armd_comedi_real)
  target_compile_definitions(armd_app PRIVATE ARMD_HAVE_COMEDI)
endif()
if(TARGET armd_mujoco)
  target_link_libraries(armd_app PUBLIC armd_mujoco)
  target_compile_definitions(armd_app PRIVATE ARMD_HAVE_MUJOCO)
endif()

add_executable(armd src/main.cpp)
target_link_libraries(armd PRIVATE armd_app)

if(ARMD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
