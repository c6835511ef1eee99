#pragma once
// The observers the viz library attaches to a run.
#include <filesystem>
#include <memory>
#include <string>

#include "sloshsph/communicator.hpp"
#include "sloshsph/observer.hpp"
#include "sloshsph/viz/frame_renderer.hpp"
#include "sloshsph/viz/vtu_export.hpp"

namespace sloshsph::viz {

// Wall-clock cost of the in-situ output, summed over the run (milliseconds).
struct OutputTimings {
  long long frames = 0;
  double render_ms = 0.0;
  double png_ms = 0.0;
  long long vtu_files = 0;
  double vtu_ms = 0.0;
};

// Maps each phase's own clock onto one run-long clock, so that the .pvd time steps increase
// even though every phase restarts its time at zero.
class RunClock {
 public:
  explicit RunClock(double step_hint) : step_hint_(step_hint > 0.0 ? step_hint : 1e-6) {}
  double run_time(const FrameState& state);
  Json save() const;
  void restore(const Json& saved);

 private:
  double step_hint_;
  double offset_ = 0.0;
  double last_ = 0.0;
  bool started_ = false;
  std::string phase_;
};

// particles_NNNNN.vtu on its trigger, walls.vtu at begin(), particles.pvd rewritten each time.
// Given the ranks of a decomposed run (more than one), it runs on every rank: each writes its
// own particles as particles_NNNNN_R.vtu, with no gather, and rank 0 writes walls.vtu, the
// particles_NNNNN.pvtu that joins the pieces, and the index, which names the .pvtu files.
class VtuObserver : public Observer {
 public:
  VtuObserver(std::filesystem::path out_dir, Compressor compressor, double period,
              std::shared_ptr<OutputTimings> timings, const Communicator* ranks = nullptr);
  void begin(const SceneInfo& scene) override;
  void observe(const FrameState& state) override;
  bool observes_own_share() const override { return ranks_ && ranks_->size() > 1; }
  // The .pvd index and the run clock: a continued run appends to the series it belongs to.
  std::string checkpoint_key() const override { return "vtu"; }
  Json save_state() const override;
  void restore_state(const Json& saved) override;

 private:
  std::filesystem::path out_dir_;
  ParticleVtuWriter writer_;
  PvdIndex index_;
  RunClock clock_;
  std::shared_ptr<OutputTimings> timings_;
  const Communicator* ranks_;
  bool writes_shared_files() const { return !ranks_ || ranks_->rank() == 0; }
};

// frame_NNNNN.png on its trigger.
class FrameObserver : public Observer {
 public:
  FrameObserver(std::shared_ptr<OffscreenContext> context, FrameStyle style,
                std::filesystem::path out_dir, std::shared_ptr<OutputTimings> timings);
  void begin(const SceneInfo& scene) override;
  void observe(const FrameState& state) override;
  // The frame count: a continued run numbers its frames on from the checkpoint's.
  std::string checkpoint_key() const override { return "frames"; }
  Json save_state() const override { return {{"frames_written", frames_written_}}; }
  void restore_state(const Json& saved) override {
    frames_written_ = saved.at("frames_written").get<long long>();
  }

 private:
  std::shared_ptr<OffscreenContext> context_;
  FrameRenderer renderer_;
  std::filesystem::path out_dir_;
  std::shared_ptr<OutputTimings> timings_;
  long long frames_written_ = 0;
};

std::string numbered_file(const std::string& stem, long long number, const std::string& extension);

}  // namespace sloshsph::viz
