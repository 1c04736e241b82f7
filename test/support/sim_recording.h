#pragma once
// Test support: the simulator's output kept in memory, to feed several estimators the same data
// without simulating it again (the simulation of a camera sequence costs as much as a run on it).
#include <Eigen/Core>
#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "clic/sim/simulator.h"

namespace clic::test {

/// Keeps every measurement in recording order; Replay() passes them on in that order.
class SimRecording : public sim::SimSink {
 public:
  void Imu(const sim::ImuSample& s, int64_t stamp_ns, int64_t record_ns) override {
    events_.emplace_back(std::in_place_index<0>, s, stamp_ns, record_ns);
  }
  void Lidar(const sim::LidarScan& scan, int64_t stamp_ns, int64_t record_ns) override {
    events_.emplace_back(std::in_place_index<1>, scan, stamp_ns, record_ns);
  }
  void Image(const sim::ImageFrame& f, int64_t stamp_ns, int64_t record_ns) override {
    events_.emplace_back(std::in_place_index<2>, f, stamp_ns, record_ns);
  }
  void Prism(const Eigen::Vector3d&, int64_t, int64_t) override {}

  void Replay(sim::SimSink* sink) const {
    for (const Event& e : events_) {
      if (const auto* s = std::get_if<0>(&e.data)) sink->Imu(*s, e.stamp_ns, e.record_ns);
      else if (const auto* l = std::get_if<1>(&e.data)) sink->Lidar(*l, e.stamp_ns, e.record_ns);
      else sink->Image(std::get<2>(e.data), e.stamp_ns, e.record_ns);
    }
  }
  size_t size() const { return events_.size(); }

 private:
  struct Event {
    template <size_t I, class T>
    Event(std::in_place_index_t<I>, const T& x, int64_t stamp, int64_t record)
        : data(std::in_place_index<I>, x), stamp_ns(stamp), record_ns(record) {}
    std::variant<sim::ImuSample, sim::LidarScan, sim::ImageFrame> data;
    int64_t stamp_ns, record_ns;
  };
  std::vector<Event> events_;
};

/// A sequence simulated once: its options, the simulator (its truth, layout and scene) and what it
/// measured, to be replayed into each run on it.
struct RecordedSequence {
  sim::SimulatorOptions options;
  sim::Simulator sim;
  SimRecording recorded;
};

/// Simulates `o` into a recording (a failed Init is a test failure, and the recording is empty).
inline std::unique_ptr<RecordedSequence> Record(const sim::SimulatorOptions& o) {
  auto s = std::make_unique<RecordedSequence>();
  s->options = o;
  std::string error;
  EXPECT_TRUE(s->sim.Init(o, &error)) << error;
  s->sim.Run(&s->recorded);
  return s;
}

}  // namespace clic::test
