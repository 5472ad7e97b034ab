# The pure model layer, tested without physics: one binary per source file of engine/model.
coevo_add_test(model_geometry_test SOURCES geometry_test.cc LIBS coevo_model)
coevo_add_test(model_robot_test SOURCES robot_test.cc LIBS coevo_model)
coevo_add_test(model_motion_test SOURCES motion_test.cc LIBS coevo_model)
coevo_add_test(model_controller_test SOURCES controller_test.cc LIBS coevo_model)
coevo_add_test(model_builtin_robots_test SOURCES builtin_robots_test.cc LIBS coevo_model)
coevo_add_test(model_random_test SOURCES random_test.cc LIBS coevo_model)
# gtest_discover_tests names tests Suite.Test; the label selects this layer: ctest -L model.
set_property(DIRECTORY PROPERTY LABELS model)
