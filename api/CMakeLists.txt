# api/: the layers above the engine and the optimizers, a library per folder, each depending only
# on the ones before it (docs/ARCHITECTURE.md, "Layers"; tests/architecture checks the link graph).
#   experiments/  specs resolved, checked and costed (coevo_spec); experiments run in this process,
#                 the physics check, statistics (coevo_experiment)
#   study/        studies: coevo paper and coevo compare (coevo_study)
#   store/        the store interface (coevo_store) and its SQLite implementation (coevo_sqlite_store)
#   service/      the gRPC service without back ends (coevo_service) and `coevo serve`'s server,
#                 which wires them (coevo_api)
add_subdirectory(experiments)
add_subdirectory(study)
add_subdirectory(store)
add_subdirectory(service)
