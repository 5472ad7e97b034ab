# The store interface alone (store.h): what the registry sees of storage, no SQLite, no gRPC.
add_library(coevo_store INTERFACE)
target_include_directories(coevo_store INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(coevo_store INTERFACE coevo_proto absl::status absl::statusor)

# Its SQLite implementation, the embedded default.
find_package(SQLite3 REQUIRED)
add_library(coevo_sqlite_store experiment_id.cc sqlite_store.cc)
target_link_libraries(coevo_sqlite_store PUBLIC coevo_store absl::synchronization PRIVATE SQLite::SQLite3 absl::strings)
coevo_store_backend(coevo_sqlite_store api/store/sqlite_store.h coevo::api::SqliteBackend)
