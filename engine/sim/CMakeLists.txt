# Physics. coevo_world: the World interface, the servo law and the engine row type (no engine).
# Each engine: its own library, the only one that includes its physics library, and one
# coevo_engine(...) call (cmake/CoevoTables.cmake) that makes it a row of sim::Engines().
# coevo_sim: the engine table, physics parameters and the one rollout over every engine.
add_library(coevo_world world.cc joint_tree.cc)
target_link_libraries(coevo_world PUBLIC coevo_model coevo_proto absl::statusor PRIVATE absl::strings)

add_library(coevo_bullet_hinge_world bullet_hinge_world.cc bullet_hinge_engine.cc)
target_link_libraries(coevo_bullet_hinge_world PUBLIC coevo_world PRIVATE coevo::bullet absl::strings)
coevo_engine(coevo_bullet_hinge_world sim/bullet_hinge_world.h coevo::sim::BulletHingeEngine)

add_library(coevo_mujoco_world mujoco_world.cc mujoco_engine.cc)
target_link_libraries(coevo_mujoco_world PUBLIC coevo_world PRIVATE coevo::mujoco absl::strings)
coevo_engine(coevo_mujoco_world sim/mujoco_world.h coevo::sim::MujocoEngine)

add_library(coevo_bullet_multibody_world bullet_multibody_world.cc bullet_multibody_engine.cc)
target_link_libraries(coevo_bullet_multibody_world PUBLIC coevo_world PRIVATE coevo_bullet_hinge_world coevo::bullet
                      absl::strings)
coevo_engine(coevo_bullet_multibody_world sim/bullet_multibody_world.h coevo::sim::BulletMultibodyEngine)

add_library(coevo_sim params.cc engines.cc rollout.cc)
coevo_link_engines(coevo_sim ${CMAKE_CURRENT_BINARY_DIR}/generated/sim/engine_table.h)
target_include_directories(coevo_sim PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(coevo_sim PUBLIC coevo_world coevo_model PRIVATE absl::strings)
