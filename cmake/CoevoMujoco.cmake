# MuJoCo from Debian's libmujoco-dev. Its mujocoConfig.cmake names an include directory of qhull
# that the package does not bring (/usr/include/libqhull_r), which CMake refuses; so the library
# and its header are found directly and wrapped once as an INTERFACE target.
if(NOT TARGET coevo::mujoco)
  find_path(COEVO_MUJOCO_INCLUDE_DIR mujoco/mujoco.h REQUIRED)
  find_library(COEVO_MUJOCO_LIBRARY NAMES mujoco REQUIRED)
  add_library(coevo_mujoco INTERFACE)
  add_library(coevo::mujoco ALIAS coevo_mujoco)
  target_include_directories(coevo_mujoco SYSTEM INTERFACE ${COEVO_MUJOCO_INCLUDE_DIR})
  target_link_libraries(coevo_mujoco INTERFACE ${COEVO_MUJOCO_LIBRARY})
endif()
