// The daemon's per-frame work in process, without I/O: the pipeline (alignment of both instruments, fusion,
// position, covariances; baseline: the bare model::fuse inside it) and the pose's JSON line, which is built once a
// frame and sent to every subscriber. The whole daemon over loopback is measured by tsattitude_loadbench.
#include <benchmark/benchmark.h>

#include <random>

#include "tsattitude/daemon/pipeline.h"
#include "tsattitude/daemon/pose_json.h"
#include "tsattitude/daemon/synthetic.h"
#include "tsattitude/formats/calibration.h"

namespace {

using namespace tsattitude;

struct Setup {
  model::SensorModel model;
  formats::SyntheticConfig syn;
  formats::StationConfig station;
  formats::NoiseConfig noise;
  Setup() {
    auto c = formats::readCalibration(std::string(TSATTITUDE_TEST_DATA_DIR) + "/bench-seed1/truth-calibration.yaml");
    model = formats::sensorModel(*c);
  }
};

void daemon_pipeline_frame(benchmark::State& state) {
  Setup s;
  daemon::SyntheticSensor sensor(s.syn, s.station, s.noise, s.model);
  daemon::Pipeline p(daemon::PipelineSettings{}, s.model, Eigen::Vector3d::Zero());
  std::mt19937_64 rng(1);
  const MonoNs t0 = 10'000'000'000;
  for (int i = 0; i < 64; ++i) {
    p.addInclinometer(sensor.inclinometerAt(t0 + i * 20'000'000, rng));
    p.addStation(sensor.stationAt(t0 + i * 20'000'000 + 5'000'000, rng));
  }
  const daemon::SpotSample spot = sensor.spotAt(t0 + 63 * 20'000'000 - 10'000'000, 1, rng);
  for (auto _ : state) {
    const daemon::Pose& pose = p.process(spot, 0);
    benchmark::DoNotOptimize(pose.body.ypr_deg);
  }
}
BENCHMARK(daemon_pipeline_frame);

void daemon_pose_json_line(benchmark::State& state) {
  Setup s;
  daemon::SyntheticSensor sensor(s.syn, s.station, s.noise, s.model);
  daemon::Pipeline p(daemon::PipelineSettings{}, s.model, Eigen::Vector3d::Zero());
  std::mt19937_64 rng(1);
  const MonoNs t = 10'000'000'000;
  p.addInclinometer(sensor.inclinometerAt(t, rng));
  p.addStation(sensor.stationAt(t, rng));
  const daemon::Pose pose = p.process(sensor.spotAt(t, 1, rng), 1'800'000'000'000'000'000);
  for (auto _ : state) {
    std::string line = nlohmann::json{{"type", "pose"}, {"pose", daemon::poseToJson(pose)}}.dump();
    benchmark::DoNotOptimize(line.data());
  }
}
BENCHMARK(daemon_pose_json_line);

}  // namespace
