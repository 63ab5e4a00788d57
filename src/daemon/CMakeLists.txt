pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
tsattitude_add_library(daemon
  SOURCES alignment.cpp daemon.cpp device_inputs.cpp event_loop.cpp frame_queue.cpp pipeline.cpp pose_json.cpp
          requests.cpp sample_timing.cpp synthetic.cpp
          tcp_server.cpp
  DEPS tsattitude::base tsattitude::model tsattitude::formats tsattitude::devices tsattitude::camera tsattitude::spot
       nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE_DEPS PkgConfig::SYSTEMD)
target_compile_definitions(tsattitude_daemon PRIVATE TSATTITUDE_VERSION="${PROJECT_VERSION}")
