# Physics. coevo_world: the World interface, the servo law and the engine row types (no engine).
# Each engine: a row library (its knobs, defaults and checks; no physics library) and a world
# library (the only one that includes its physics library), and one coevo_engine(...) call
# (cmake/CoevoTables.cmake) that makes it a row of sim::Engines() and a builder of sim::BuildWorld.
# coevo_sim_params: the engine table and the physics parameters, with no physics library.
# coevo_sim: the worlds of every engine and the one rollout over them.
add_library(coevo_world world.cc joint_tree.cc)
target_link_libraries(coevo_world PUBLIC coevo_model coevo_proto absl::statusor PRIVATE absl::strings)

add_library(coevo_bullet_hinge_engine bullet_hinge_engine.cc)
target_link_libraries(coevo_bullet_hinge_engine PUBLIC coevo_world PRIVATE absl::strings)
add_library(coevo_bullet_hinge_world bullet_hinge_world.cc)
target_link_libraries(coevo_bullet_hinge_world PUBLIC coevo_world PRIVATE coevo::bullet absl::strings)
coevo_engine(coevo_bullet_hinge_engine coevo_bullet_hinge_world sim/bullet_hinge_world.h coevo::sim::BulletHingeEngine
             coevo::sim::BulletHingeWorldBuilder)

add_library(coevo_mujoco_engine mujoco_engine.cc)
target_link_libraries(coevo_mujoco_engine PUBLIC coevo_world PRIVATE absl::strings)
add_library(coevo_mujoco_world mujoco_world.cc)
target_link_libraries(coevo_mujoco_world PUBLIC coevo_world PRIVATE coevo::mujoco absl::strings)
coevo_engine(coevo_mujoco_engine coevo_mujoco_world sim/mujoco_world.h coevo::sim::MujocoEngine
             coevo::sim::MujocoWorldBuilder)

add_library(coevo_bullet_multibody_engine bullet_multibody_engine.cc)
target_link_libraries(coevo_bullet_multibody_engine PUBLIC coevo_world PRIVATE coevo_bullet_hinge_engine)
add_library(coevo_bullet_multibody_world bullet_multibody_world.cc)
target_link_libraries(coevo_bullet_multibody_world PUBLIC coevo_world PRIVATE coevo_bullet_hinge_world coevo::bullet
                      absl::strings)
coevo_engine(coevo_bullet_multibody_engine coevo_bullet_multibody_world sim/bullet_multibody_world.h
             coevo::sim::BulletMultibodyEngine coevo::sim::BulletMultibodyWorldBuilder)

add_library(coevo_sim_params params.cc engines.cc)
coevo_link_engines(coevo_sim_params ${CMAKE_CURRENT_BINARY_DIR}/generated/sim/engine_table.h)
target_include_directories(coevo_sim_params PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(coevo_sim_params PUBLIC coevo_world coevo_model PRIVATE absl::strings)

add_library(coevo_sim rollout.cc worlds.cc)
coevo_link_worlds(coevo_sim ${CMAKE_CURRENT_BINARY_DIR}/generated/sim/world_table.h)
target_include_directories(coevo_sim PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(coevo_sim PUBLIC coevo_sim_params coevo_world coevo_model PRIVATE absl::strings)
