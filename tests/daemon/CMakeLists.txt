tsattitude_add_test(daemon_test
  SOURCES alignment_test.cpp config_test.cpp event_loop_test.cpp pipeline_test.cpp
  DEPS tsattitude::daemon tsattitude::formats)
# tsattituded as a process on loopback: the protocol, limits, truth, gpsd clients, signals.
tsattitude_add_test(daemon_process_test SOURCES daemon_process_test.cpp
  DEPS tsattitude::daemon tsattitude::formats nlohmann_json::nlohmann_json TIMEOUT 120)
add_dependencies(daemon_process_test tsattituded tsattitude)
tsattitude_add_test(daemon_systemd_test SOURCES systemd_test.cpp DEPS nlohmann_json::nlohmann_json tsattitude::base
  TIMEOUT 120)
add_dependencies(daemon_systemd_test tsattituded tsattitude)
# The two ports' request parsers (also fuzzed: tests/fuzz/protocol_request_fuzz, gpsd_request_fuzz).
tsattitude_add_test(daemon_requests_test SOURCES requests_test.cpp DEPS tsattitude::daemon nlohmann_json::nlohmann_json)
