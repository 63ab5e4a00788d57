tsattitude_add_test(sim_devices_test
  SOURCES geocom_sim_test.cpp inclinometer_sim_test.cpp table_sim_test.cpp
  DEPS tsattitude::sim_devices tsattitude::devices TIMEOUT 180)
