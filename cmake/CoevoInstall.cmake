# `cmake --install build --prefix P`: the libraries (static), their public headers under
# P/include/coevo, the .proto files under P/share/coevo/proto, the coevo CLI, and a CMake package
# (P/lib/cmake/coevo) whose targets are namespaced: find_package(coevo CONFIG REQUIRED), then
# link coevo::optimizers, coevo::eval, coevo::client, ... (docs/EMBEDDING.md).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(COEVO_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/coevo)
set(COEVO_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/coevo)

# target -> its name in the package (coevo::NAME)
set(COEVO_EXPORTED
  coevo_proto:proto coevo_service_proto:service_proto coevo_io:io coevo_bullet:bullet coevo_mujoco:mujoco
  coevo_model:model coevo_world:world coevo_bullet_hinge_engine:bullet_hinge_engine
  coevo_bullet_hinge_world:bullet_hinge_world coevo_mujoco_engine:mujoco_engine coevo_mujoco_world:mujoco_world
  coevo_bullet_multibody_engine:bullet_multibody_engine coevo_bullet_multibody_world:bullet_multibody_world
  coevo_sim_params:sim_params coevo_sim:sim coevo_evaluator:evaluator coevo_eval:eval coevo_mpi_eval:mpi_eval
  coevo_optimizers:optimizers coevo_spec:spec coevo_experiment:experiment coevo_study:study coevo_store:store
  coevo_sqlite_store:sqlite_store coevo_service:service coevo_api:api coevo_client:client coevo_worker:worker)
set(_coevo_targets)
foreach(_pair ${COEVO_EXPORTED})
  string(REPLACE ":" ";" _pair ${_pair})
  list(GET _pair 0 _target)
  list(GET _pair 1 _name)
  set_target_properties(${_target} PROPERTIES EXPORT_NAME ${_name})
  get_target_property(_type ${_target} TYPE)
  if(_type STREQUAL "INTERFACE_LIBRARY")
    target_include_directories(${_target} INTERFACE $<INSTALL_INTERFACE:${COEVO_INSTALL_INCLUDEDIR}>)
  else()
    target_include_directories(${_target} PUBLIC $<INSTALL_INTERFACE:${COEVO_INSTALL_INCLUDEDIR}>)
  endif()
  list(APPEND _coevo_targets ${_target})
endforeach()

install(TARGETS ${_coevo_targets} EXPORT coevoTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS coevo RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Headers keep the paths the sources include them by ("api/experiments/local_run.h", "eval/evaluator.h",
# "cpp/client.h", "coevo/v1/experiment.pb.h"), under one include directory.
foreach(_dir api optimizers engine/model engine/sim engine/eval clients/cpp proto/io)
  get_filename_component(_leaf ${_dir} NAME)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${_dir}/ DESTINATION ${COEVO_INSTALL_INCLUDEDIR}/${_leaf}
          FILES_MATCHING PATTERN "*.h")
endforeach()
install(DIRECTORY ${PROJECT_BINARY_DIR}/proto/gen/coevo DESTINATION ${COEVO_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.pb.h")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/proto/coevo DESTINATION ${CMAKE_INSTALL_DATADIR}/coevo/proto
        FILES_MATCHING PATTERN "*.proto")

install(EXPORT coevoTargets NAMESPACE coevo:: DESTINATION ${COEVO_INSTALL_CMAKEDIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/coevoConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/coevoConfig.cmake INSTALL_DESTINATION ${COEVO_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/coevoConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/coevoConfig.cmake ${PROJECT_BINARY_DIR}/coevoConfigVersion.cmake
        DESTINATION ${COEVO_INSTALL_CMAKEDIR})
