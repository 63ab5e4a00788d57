#include "tsattitude/sim/devices/table_sim.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <optional>
#include <vector>

#include "tsattitude/base/parse.h"

namespace tsattitude::sim {

namespace {

struct Node {
  const char* keyword;
  std::vector<Node> children;
};

const Node& tree() {
  static const Node root{"", {{"Interlock", {{"Reset", {}}, {"Close", {}}, {"Open", {}}}},
                              {"Mode", {{"Position", {}}, {"Rate", {}}, {"Off", {}}}},
                              {"Demand", {{"Position", {}}, {"DeltaPosition", {}}, {"Rate", {}}}},
                              {"Read", {{"Position", {}}, {"Rate", {}}, {"Acceleration", {}}}},
                              {"Limit", {{"Rate", {}}, {"Acceleration", {}}, {"Absolute", {}}}},
                              {"Status", {{"CSR", {}}, {"ECP", {}}}},
                              {"Utility", {{"Format", {}}}}}};
  return root;
}

std::string lower(std::string_view s) {
  std::string out;
  for (char c : s) out.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
  return out;
}

const Node* child(const Node& node, std::string_view token) {
  std::string t = lower(token);
  if (t.empty()) return nullptr;
  for (const Node& c : node.children) {
    std::string k = lower(c.keyword);
    if (k.compare(0, t.size(), t) == 0) return &c;
  }
  return nullptr;
}

std::string num(double v) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.5f", v);
  return buf;
}

}  // namespace

AclTableSimulator::AclTableSimulator(AclTableSimConfig config, TableMotion& table)
    : SimulatorBase("acl-table-sim", config.seed), table_(table), config_(std::move(config)),
      framing_(devices::makeAclFraming(config_.framing)) {
  if (!framing_) framing_ = std::make_unique<devices::AclLineFraming>();
}

void AclTableSimulator::holdInterlockOpen(bool held) {
  if (held) tripInterlock();
  std::lock_guard<std::mutex> lock(mutex_);
  interlock_held_open_ = held;
}

void AclTableSimulator::tripInterlock() {
  std::lock_guard<std::mutex> lock(mutex_);
  MonoNs now = monotonicNowNs();
  for (int a = 1; a <= 3; ++a) {
    interlock_closed_[static_cast<size_t>(a - 1)] = false;
    mode_[static_cast<size_t>(a - 1)] = 'O';
    table_.setPosition(a, table_.axis(a, now).position_deg, now);
  }
}

devices::AclReply AclTableSimulator::execute(std::string_view message, MonoNs now) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> outputs;
  int error = 0;
  std::vector<const Node*> subsystem;  // path of the current subsystem
  for (std::string_view cmd : splitFields(message, ';')) {
    cmd = trim(cmd);
    if (cmd.empty()) continue;
    if (cmd[0] == '*') {
      std::string c = lower(cmd);
      if (c == "*idn?") outputs.push_back(config_.identity);
      else if (c == "*rst" || c == "*cls") {}
      else if (c == "*stb?") outputs.push_back("0");
      else error = 2;
      continue;
    }
    size_t space = cmd.find(' ');
    std::string_view header = cmd.substr(0, space);
    std::string_view args = space == std::string_view::npos ? std::string_view() : trim(cmd.substr(space + 1));
    bool query = !header.empty() && header.back() == '?';
    if (query) header.remove_suffix(1);
    std::vector<const Node*> path;
    if (!header.empty() && header[0] == ':') {
      header.remove_prefix(1);
    } else {
      path = subsystem;
    }
    bool bad = false;
    for (std::string_view token : splitFields(header, ':')) {
      const Node* c = child(path.empty() ? tree() : *path.back(), token);
      if (!c) {
        bad = true;
        break;
      }
      path.push_back(c);
    }
    if (bad || path.empty()) {
      error = 2;  // unknown header [inference]
      continue;
    }
    subsystem.assign(path.begin(), path.end() - 1);
    std::string top = path[0]->keyword;
    std::string leaf = path.size() > 1 ? path[1]->keyword : "";
    auto argv = args.empty() ? std::vector<std::string_view>{} : splitFields(args, ',');
    auto axisArg = [&](size_t i) -> int {
      if (i >= argv.size()) return 0;
      auto v = parseInt(trim(argv[i]));
      return v && *v >= 1 && *v <= 3 ? static_cast<int>(*v) : 0;
    };
    auto axesArg = [&](size_t i) -> std::vector<int> {
      if (i < argv.size() && lower(trim(argv[i])) == "all") return {1, 2, 3};
      int a = axisArg(i);
      return a ? std::vector<int>{a} : std::vector<int>{};
    };
    auto numArg = [&](size_t i) -> std::optional<double> {
      if (i >= argv.size()) return std::nullopt;
      auto v = parseDouble(trim(argv[i]));
      return v && std::isfinite(*v) ? v : std::nullopt;
    };
    if (top == "Interlock" && !query) {
      if (leaf == "Reset") continue;
      auto axes = axesArg(0);
      if (axes.empty() || leaf.empty()) {
        error = 3;
        continue;
      }
      for (int a : axes) {
        interlock_closed_[static_cast<size_t>(a - 1)] = leaf == "Close" && !interlock_held_open_;
        if (leaf == "Open") {
          mode_[static_cast<size_t>(a - 1)] = 'O';
          table_.setPosition(a, table_.axis(a, now).position_deg, now);
        }
      }
    } else if (top == "Mode") {
      if (query) {
        int a = axisArg(0);
        if (!a) {
          error = 3;
          continue;
        }
        char m = mode_[static_cast<size_t>(a - 1)];
        const char* word = m == 'P' ? "Position" : m == 'R' ? "Rate" : "Off";
        outputs.push_back(config_.mode_as_words ? word : std::string(1, m));
        continue;
      }
      char m = 0;
      std::vector<int> axes;
      if (!leaf.empty()) {
        m = leaf[0];
        axes = axesArg(0);
      } else {
        axes = axesArg(0);
        m = argv.size() > 1 ? devices::parseAclMode(argv[1]) : 0;
      }
      if (axes.empty() || (m != 'P' && m != 'R' && m != 'O')) {
        error = 3;
        continue;
      }
      for (int a : axes) {
        if (!interlock_closed_[static_cast<size_t>(a - 1)] && m != 'O') {
          error = 1;
          continue;
        }
        mode_[static_cast<size_t>(a - 1)] = m;
      }
    } else if (top == "Demand" && (leaf == "Position" || leaf == "DeltaPosition")) {
      int a = axisArg(0);
      if (!a) {
        error = 3;
        continue;
      }
      if (query) {
        outputs.push_back(num(table_.axis(a, now).demand_deg));
        continue;
      }
      auto v = numArg(1);
      if (!v || (leaf == "DeltaPosition" && std::fabs(*v) > 180.0)) {
        error = 3;
        continue;
      }
      if (!interlock_closed_[static_cast<size_t>(a - 1)] || mode_[static_cast<size_t>(a - 1)] != 'P') {
        error = 1;  // refused: interlock open or not in position mode
        continue;
      }
      double target = leaf == "Position" ? *v : table_.axis(a, now).demand_deg + *v;
      table_.setDemand(a, target, now);
      if (a == 1 && leaf == "Position") ++moves_;
    } else if (top == "Read" && !leaf.empty()) {
      int a = axisArg(0);
      if (!a) {
        error = 3;
        continue;
      }
      TableMotion::AxisState s = table_.axis(a, now);
      outputs.push_back(num(leaf == "Position" ? s.position_deg : leaf == "Rate" ? s.rate_deg_s : s.accel_deg_s2));
    } else if (top == "Limit" && !query && (leaf == "Rate" || leaf == "Acceleration")) {
      int a = axisArg(1);
      auto v = numArg(2);
      if (!a || !v || *v <= 0) {
        error = 3;
        continue;
      }
      // Only the position-mode limits move this simulator.
      if (lower(trim(argv[0])).compare(0, 3, "pos") == 0) {
        AxisLimits l = table_.limits(a);
        (leaf == "Rate" ? l.max_rate_deg_s : l.max_accel_deg_s2) = *v;
        table_.setLimits(a, l);
      }
    } else if (top == "Status" && leaf == "CSR" && query) {
      std::string reg = argv.empty() ? "" : lower(trim(argv[0]));
      if (reg.size() != 5 || reg[0] != 'a' || reg[1] < '1' || reg[1] > '3' || reg.substr(2) != "dyn") {
        error = 3;
        continue;
      }
      int a = reg[1] - '0';
      long value = table_.axis(a, now).profile_complete ? (1L << 8) : 0;
      if (argv.size() > 1) {
        auto bit = parseInt(trim(argv[1]));
        outputs.push_back(bit && *bit >= 0 && *bit < 32 ? std::to_string((value >> *bit) & 1) : "0");
      } else {
        outputs.push_back(std::to_string(value));
      }
    } else if (top == "Utility") {
      // formats other than ASCII float are not simulated
    } else {
      error = 2;
    }
  }
  std::string data;
  for (size_t i = 0; i < outputs.size(); ++i) data += (i ? ";" : "") + outputs[i];
  return devices::AclReply{error, data};
}

void AclTableSimulator::onBytes(const std::uint8_t* data, std::size_t n, MonoNs now) {
  lines_.feed(data, n, [&](const serial::LineSplitter::Event& e) {
    if (e.kind != serial::LineSplitter::Event::kLine) return;
    countRequest();
    bool has_query = e.line.find('?') != std::string_view::npos;
    const std::uint64_t moves_before = moves_;
    devices::AclReply r = execute(e.line, now);
    if (move_hook_) {
      for (std::uint64_t m = moves_before + 1; m <= moves_; ++m) move_hook_(m);
    }
    if (has_query || framing_->commandsAnswered()) reply(framing_->encode(r));
  });
}

}  // namespace tsattitude::sim
