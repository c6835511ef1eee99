#pragma once
// What the case asks the viz library to produce, read from the case's "output" object.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sloshsph/communicator.hpp"
#include "sloshsph/config.hpp"
#include "sloshsph/observer.hpp"
#include "sloshsph/viz/frame_renderer.hpp"
#include "sloshsph/viz/plots.hpp"
#include "sloshsph/viz/vtu_export.hpp"

namespace sloshsph::viz {

struct OutputTimings;

struct FrameSettings {
  double every = 0.02;  // s of simulated time
  FrameStyle style;
  bool movie = false;
  int movie_fps = 25;
};

struct VtuSettings {
  double every = 0.1;
  Compressor compressor = Compressor::zlib;
};

struct PlotSettings {
  bool pressures = true;
  bool analytic_check = true;
  PlotSize size;
};

class OutputPlan {
 public:
  // Reads the viz-owned keys "frames", "vtu" and "plots" of the output object (each optional;
  // an absent key builds nothing, and with none of them no GL context is ever created).
  // Throws ConfigError on bad values. Does not call output.finish(): the solver reads other
  // keys of the same node and finishes it.
  static OutputPlan parse(ConfigNode& output);

  bool wants_anything() const { return frames || vtu || plots; }

  // Observers to attach to the run, with their triggers; out_dir must exist. Given the ranks
  // of a decomposed run: on rank 0 all of them, on the others those that write their own
  // share (the VTU pieces), in the same order.
  std::vector<ScheduledObserver> make_observers(const std::filesystem::path& out_dir,
                                                const Communicator* ranks = nullptr);

  // After the run: movie from the frames (if requested) and plots from the CSV files the
  // solver wrote into out_dir (if requested). Returns lines naming what it wrote or skipped.
  std::vector<std::string> finish_run(const std::filesystem::path& out_dir);

  std::optional<FrameSettings> frames;
  std::optional<VtuSettings> vtu;
  std::optional<PlotSettings> plots;

 private:
  std::shared_ptr<OffscreenContext> context_;  // created on first need, one per run
  std::shared_ptr<OutputTimings> timings_;
  int vtu_pieces_ = 1;
};

// Assembles frame_%05d.png in `dir` into movie.mp4 (ffmpeg on PATH) or movie.ogv (VTK's
// Ogg/Theora writer); returns a line saying what happened.
std::string assemble_movie(const std::filesystem::path& dir, int fps);

}  // namespace sloshsph::viz
