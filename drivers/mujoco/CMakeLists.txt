# The MuJoCo plant (hal.backend: mujoco): the arm of config/mujoco/pitch_roll.xml behind
# the HAL, with the simulated backend's sensor path. Needs libmujoco-dev (2.2).
# Debian's 2.2.2 package lists /usr/include/libqhull_r/ (absent without libqhull-dev) among
# the imported target's include directories; keep only the directories that exist.
get_target_property(_mujoco_includes mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
set(_mujoco_existing "")
foreach(_dir IN LISTS _mujoco_includes)
  if(EXISTS "${_dir}")
    list(APPEND _mujoco_existing "${_dir}")
  endif()
endforeach()
set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_mujoco_existing}")

add_library(armd_mujoco STATIC
  mujoco_arm.cpp
  mujoco_backend.cpp
  mujoco_config.cpp
)
target_include_directories(armd_mujoco PUBLIC ${PROJECT_SOURCE_DIR}/drivers)
target_link_libraries(armd_mujoco PUBLIC armd_sim mujoco::mujoco)
