#include "sloshsph/viz/observers.hpp"

#include <chrono>
#include <cstdio>

namespace sloshsph::viz {

namespace {
using Clock = std::chrono::steady_clock;
double milliseconds_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}
}  // namespace

std::string numbered_file(const std::string& stem, long long number, const std::string& extension) {
  char digits[24];
  std::snprintf(digits, sizeof digits, "%05lld", number);
  return stem + "_" + digits + extension;
}

double RunClock::run_time(const FrameState& state) {
  if (started_ && state.phase != phase_ && state.time + offset_ <= last_) {
    offset_ = last_ + step_hint_ - state.time;  // the new phase continues where the last stopped
  }
  started_ = true;
  phase_ = state.phase;
  last_ = state.time + offset_;
  return last_;
}

Json RunClock::save() const {
  return {{"offset", offset_}, {"last", last_}, {"started", started_}, {"phase", phase_}};
}

void RunClock::restore(const Json& saved) {
  offset_ = saved.at("offset").get<double>();
  last_ = saved.at("last").get<double>();
  started_ = saved.at("started").get<bool>();
  phase_ = saved.at("phase").get<std::string>();
}

VtuObserver::VtuObserver(std::filesystem::path out_dir, Compressor compressor, double period,
                         std::shared_ptr<OutputTimings> timings, const Communicator* ranks)
    : out_dir_(std::move(out_dir)),
      writer_(compressor),
      clock_(period),
      timings_(std::move(timings)),
      ranks_(ranks) {}

void VtuObserver::begin(const SceneInfo& scene) {
  if (writes_shared_files()) write_walls_vtu(scene, out_dir_ / "walls.vtu");
}

void VtuObserver::observe(const FrameState& state) {
  const auto start = Clock::now();
  const std::string stem =
      numbered_file("particles", static_cast<long long>(index_.entries().size()), "");
  std::string file = stem + ".vtu";
  if (state.pieces > 1) {
    const auto piece_file = [&](int piece) { return stem + "_" + std::to_string(piece) + ".vtu"; };
    writer_.write(state, out_dir_ / piece_file(state.piece));
    // Every rank's piece is on disk before the summary and the index name it (collective).
    ranks_->any(false);
    file = stem + ".pvtu";
    if (writes_shared_files()) {
      std::vector<std::string> pieces;
      for (int piece = 0; piece < state.pieces; ++piece) pieces.push_back(piece_file(piece));
      writer_.write_summary(out_dir_ / file, pieces);
    }
  } else {
    writer_.write(state, out_dir_ / file);
  }
  index_.add({clock_.run_time(state), state.phase, state.time, file});
  if (writes_shared_files()) index_.write(out_dir_ / "particles.pvd");
  if (timings_) ++timings_->vtu_files, timings_->vtu_ms += milliseconds_since(start);
}

Json VtuObserver::save_state() const {
  Json entries = Json::array();
  for (const auto& e : index_.entries())
    entries.push_back(
        {{"time", e.time}, {"phase", e.phase}, {"phase_time", e.phase_time}, {"file", e.file}});
  return {{"entries", entries}, {"clock", clock_.save()}};
}

void VtuObserver::restore_state(const Json& saved) {
  // Files the interrupted run wrote after the checkpoint are overwritten as the run repeats
  // those steps; the index drops them now.
  index_ = PvdIndex();
  for (const auto& e : saved.at("entries")) {
    index_.add({e.at("time").get<double>(), e.at("phase").get<std::string>(),
                e.at("phase_time").get<double>(), e.at("file").get<std::string>()});
  }
  clock_.restore(saved.at("clock"));
}

FrameObserver::FrameObserver(std::shared_ptr<OffscreenContext> context, FrameStyle style,
                             std::filesystem::path out_dir, std::shared_ptr<OutputTimings> timings)
    : context_(std::move(context)),
      renderer_(*context_, std::move(style)),
      out_dir_(std::move(out_dir)),
      timings_(std::move(timings)) {}

void FrameObserver::begin(const SceneInfo& scene) {
  renderer_.set_scene(scene);
}

void FrameObserver::observe(const FrameState& state) {
  const long long number = frames_written_++;
  auto start = Clock::now();
  renderer_.render(state);
  const double render_ms = milliseconds_since(start);
  start = Clock::now();
  context_->write_png(out_dir_ / numbered_file("frame", number, ".png"));
  if (timings_) {
    ++timings_->frames;
    timings_->render_ms += render_ms;
    timings_->png_ms += milliseconds_since(start);
  }
}

}  // namespace sloshsph::viz
