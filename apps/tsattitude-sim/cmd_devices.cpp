// tsattitude-sim devices [--config SIM.yaml]: starts the simulated total station, inclinometer and rotary table,
// prints one JSON line naming where each listens, then runs until SIGTERM or SIGINT (the handler only sets a flag).
#include <poll.h>

#include <csignal>
#include <iostream>

#include "command.h"
#include "tsattitude/base/log.h"
#include "tsattitude/sim/devices/instruments.h"

namespace tsattitude::cli {
namespace {

volatile std::sig_atomic_t g_stop = 0;
void onSignal(int) { g_stop = 1; }

std::function<int()> setupDevices(CLI::App& app) {
  auto config_path = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("devices", "simulated instruments speaking their real bytes (pty and TCP)");
  cmd->add_option("--config", *config_path, "SIM.yaml (keys in docs/simulator.md)")->check(CLI::ExistingFile);
  return [config_path] {
    sim::DeviceSimConfig config;
    if (!config_path->empty()) {
      auto loaded = sim::loadDeviceSimConfig(*config_path);
      if (!loaded) {
        log::error("sim", loaded.message());
        return 1;
      }
      config = *loaded;
    }
    struct sigaction sa{};
    sa.sa_handler = onSignal;
    sigaction(SIGTERM, &sa, nullptr);
    sigaction(SIGINT, &sa, nullptr);
    sim::SimulatedInstruments instruments(config);
    if (auto s = instruments.start(); !s) {
      log::error("sim", s.message());
      return 1;
    }
    std::cout << instruments.describeJson() << std::endl;
    while (!g_stop) ::poll(nullptr, 0, 100);  // the simulators run on their own threads
    instruments.stop();
    return 0;
  };
}

}  // namespace

TSATTITUDE_REGISTER_COMMAND(setupDevices);

}  // namespace tsattitude::cli
