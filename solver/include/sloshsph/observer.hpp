#pragma once
// Analyzer role (HOOMD-blue): something that looks at the run on a trigger and never changes it.
#include <memory>
#include <string>

#include "sloshsph/config.hpp"
#include "sloshsph/view.hpp"

namespace sloshsph {

class Observer {
 public:
  virtual ~Observer() = default;
  virtual void begin(const SceneInfo& /*scene*/) {}
  virtual void observe(const FrameState& state) = 0;
  virtual void end(const FrameState& /*final_state*/) {}
  // Decomposed over ranks, an observer that answers true runs on every rank and observes that
  // rank's own particles (FrameState::piece of FrameState::pieces: parallel output, one file
  // per rank), with no gather; the others run on rank 0 only, on the gathered state. On one
  // process the two are the same.
  virtual bool observes_own_share() const { return false; }
  // Checkpointing, as for analyzers: an observer with a key has its save_state() stored in
  // checkpoints, and restore_state() lets a continued run carry on where the checkpoint was
  // (file numbering, indexes) instead of starting its outputs over.
  virtual std::string checkpoint_key() const { return {}; }
  virtual Json save_state() const { return Json::object(); }
  virtual void restore_state(const Json& /*saved*/) {}
};

// Fires every `period` seconds of simulated time (period 0: every step). Firing times are
// start + k * period, computed afresh each time so that no rounding accumulates.
class PeriodicTrigger {
 public:
  explicit PeriodicTrigger(double period, double start = 0.0) : period_(period), start_(start) {}
  bool due(double time) const { return period_ <= 0.0 || time >= next_time() - tolerance(); }
  void advance(double time) {
    if (period_ <= 0.0) return;
    while (next_time() <= time + tolerance()) ++fired_;
  }
  double period() const { return period_; }
  double start() const { return start_; }
  double next_time() const { return start_ + static_cast<double>(fired_) * period_; }
  long long fired() const { return fired_; }
  void restore(double start, long long fired) { start_ = start, fired_ = fired; }

 private:
  double tolerance() const { return 1e-9 * period_; }
  double period_;
  double start_;
  long long fired_ = 0;
};

struct ScheduledObserver {
  std::unique_ptr<Observer> observer;
  PeriodicTrigger trigger;
};

}  // namespace sloshsph
