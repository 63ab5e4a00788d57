tsattitude_add_test(sim_devices_test
  SOURCES geocom_sim_test.cpp inclinometer_sim_test.cpp table_sim_test.cpp keyed_noise_test.cpp
  DEPS tsattitude::sim_devices tsattitude::devices TIMEOUT 180)
# Runs the built programs as child processes.
tsattitude_add_test(sim_devices_probe_test
  SOURCES probe_test.cpp
  DEPS tsattitude::sim_devices TIMEOUT 180)
add_dependencies(sim_devices_probe_test tsattitude tsattitude-sim)
