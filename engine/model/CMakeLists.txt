# The pure model: geometry, configurations, motion sequences, the controller. No physics.
add_library(coevo_model geometry.cc robot.cc motion.cc controller.cc builtin_robots.cc random.cc)
target_include_directories(coevo_model PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/engine>)
target_link_libraries(coevo_model PUBLIC coevo_proto Eigen3::Eigen absl::status absl::statusor
                                         PRIVATE absl::strings)
