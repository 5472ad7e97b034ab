# Physics: the only library that includes Bullet, and it does so privately.
add_library(coevo_sim params.cc world.cc rollout.cc)
target_link_libraries(coevo_sim PUBLIC coevo_model PRIVATE coevo::bullet absl::strings)
