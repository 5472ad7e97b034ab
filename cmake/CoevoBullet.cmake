# Bullet's BulletConfig.cmake only sets variables; wrap them once as an INTERFACE target.
# Debian ships single- and double-precision builds; coevo uses the single-precision one.
find_package(Bullet REQUIRED CONFIG)
if(NOT TARGET coevo::bullet)
  add_library(coevo_bullet INTERFACE)
  add_library(coevo::bullet ALIAS coevo_bullet)
  target_include_directories(coevo_bullet SYSTEM INTERFACE ${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIR})
  target_link_directories(coevo_bullet INTERFACE ${BULLET_ROOT_DIR}/${BULLET_LIBRARY_DIRS})
  target_link_libraries(coevo_bullet INTERFACE BulletDynamics BulletCollision LinearMath)
  if(BULLET_DEFINITIONS)
    separate_arguments(_coevo_bullet_defs UNIX_COMMAND "${BULLET_DEFINITIONS}")
    target_compile_definitions(coevo_bullet INTERFACE ${_coevo_bullet_defs})
  endif()
endif()
