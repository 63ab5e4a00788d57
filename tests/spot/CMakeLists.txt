tsattitude_add_test(spot_accuracy_test SOURCES spot_accuracy_test.cpp
  DEPS tsattitude::spot tsattitude::sim_render Eigen3::Eigen)
