// ns per spline query, with and without Jacobians w.r.t. the control points.
//   clic_bench_spline [--benchmark_filter=...] [--benchmark_repetitions=N]
#include <benchmark/benchmark.h>

#include <random>

#include "clic/spline/trajectory.h"

namespace {

using clic::spline::CubicTrajectory;

/// A 30 s trajectory (1000 knots at 0.03 s) with random rotation/position increments.
const CubicTrajectory& Trajectory() {
  static const CubicTrajectory traj = [] {
    std::mt19937 rng(7);
    std::normal_distribution<double> n(0.0, 0.2);
    CubicTrajectory t(30000000, 0);
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (int i = 0; i < 1003; ++i) {
      t.PushKnot(q, p);
      q = clic::so3::Plus(q, Eigen::Vector3d(n(rng), n(rng), n(rng)));
      p += Eigen::Vector3d(n(rng), n(rng), n(rng));
    }
    return t;
  }();
  return traj;
}

/// Query times spread over the whole range (a fixed pseudo-random sequence).
std::vector<int64_t> Times() {
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<int64_t> u(Trajectory().MinTimeNs(), Trajectory().MaxTimeNs());
  std::vector<int64_t> t(4096);
  for (auto& x : t) x = u(rng);
  return t;
}

template <typename F>
void Run(benchmark::State& state, F&& query) {
  const std::vector<int64_t> times = Times();
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(query(times[i++ & 4095]));
  }
  state.SetItemsProcessed(state.iterations());
}

void Locate(benchmark::State& s) { Run(s, [](int64_t t) { return Trajectory().Locate(t); }); }
void Rotation(benchmark::State& s) { Run(s, [](int64_t t) { return Trajectory().Rotation(t); }); }
void RotationJ(benchmark::State& s) {
  CubicTrajectory::So3Jac J;
  Run(s, [&](int64_t t) { return Trajectory().Rotation(t, &J); });
}
void AngularVelocity(benchmark::State& s) { Run(s, [](int64_t t) { return Trajectory().AngularVelocity(t); }); }
void AngularVelocityJ(benchmark::State& s) {
  CubicTrajectory::So3Jac J;
  Run(s, [&](int64_t t) { return Trajectory().AngularVelocity(t, &J); });
}
void AngularAcceleration(benchmark::State& s) {
  Run(s, [](int64_t t) { return Trajectory().AngularAcceleration(t); });
}
void AngularAccelerationJ(benchmark::State& s) {
  CubicTrajectory::So3Jac J;
  Run(s, [&](int64_t t) { return Trajectory().AngularAcceleration(t, &J); });
}
void Position(benchmark::State& s) { Run(s, [](int64_t t) { return Trajectory().Position(t); }); }
void PositionJ(benchmark::State& s) {
  CubicTrajectory::RdJac J;
  Run(s, [&](int64_t t) { return Trajectory().Position(t, &J); });
}
void Acceleration(benchmark::State& s) { Run(s, [](int64_t t) { return Trajectory().Acceleration(t); }); }
void AccelerationJ(benchmark::State& s) {
  CubicTrajectory::RdJac J;
  Run(s, [&](int64_t t) { return Trajectory().Acceleration(t, &J); });
}
void Pose(benchmark::State& s) { Run(s, [](int64_t t) { return Trajectory().PoseAt(t); }); }

BENCHMARK(Locate);
BENCHMARK(Rotation);
BENCHMARK(RotationJ);
BENCHMARK(AngularVelocity);
BENCHMARK(AngularVelocityJ);
BENCHMARK(AngularAcceleration);
BENCHMARK(AngularAccelerationJ);
BENCHMARK(Position);
BENCHMARK(PositionJ);
BENCHMARK(Acceleration);
BENCHMARK(AccelerationJ);
BENCHMARK(Pose);

}  // namespace

BENCHMARK_MAIN();
