# The layers' claims (docs/ARCHITECTURE.md, "Layers"), checked on the build's own link graph: what
# each interface library links, directly or through others, holds no back end it must not see.
include(CoevoLinkClosure)

# The physics libraries (Bullet's, MuJoCo's, and the targets that wrap them) and the stores'.
set(physics "^(coevo_bullet|coevo_mujoco|bulletdynamics|bulletcollision|linearmath|mujoco)$|libmujoco|libbullet")
set(store "^(coevo_sqlite_store|sqlite::sqlite3|sqlite3)$|libsqlite3")
set(rpc "^(grpc|grpc\\+\\+|grpc::grpc\\+\\+|grpc::grpc|coevo_service_proto)$")
set(backends "^(tbb::tbb|tbb|mpi::mpi_cxx|coevo_eval|coevo_mpi_eval)$")

coevo_link_closure_test(architecture.the_service_links_no_store_and_no_physics coevo_service "${physics}|${store}|${backends}")
coevo_link_closure_test(architecture.specs_link_no_physics coevo_spec "${physics}|${store}|${rpc}|${backends}")
coevo_link_closure_test(architecture.the_physics_parameters_link_no_physics coevo_sim_params "${physics}")
coevo_link_closure_test(architecture.the_optimizers_link_no_physics_no_store_and_no_grpc coevo_optimizers
                        "${physics}|${store}|${rpc}|${backends}")
coevo_link_closure_test(architecture.the_evaluator_interface_links_no_back_end coevo_evaluator "${physics}|${backends}")
coevo_link_closure_test(architecture.the_store_interface_links_no_store coevo_store "${store}|${physics}")
# The control: the simulation links the engines' physics, and the check says so.
coevo_link_closure_test(architecture.the_check_sees_the_physics_the_simulation_links coevo_sim "${physics}" WILL_FAIL)
