#include "sloshsph/viz/output_plan.hpp"

#include <cstdio>
#include <exception>

#include "sloshsph/viz/observers.hpp"

namespace sloshsph::viz {

namespace {

FrameSettings parse_frames(ConfigNode node) {
  FrameSettings f;
  FrameStyle& s = f.style;
  f.every = node.number("every", f.every, Range::non_negative());
  s.width = static_cast<int>(node.integer("width", s.width, Range::closed(16, 8192)));
  s.height = static_cast<int>(node.integer("height", s.height, Range::closed(16, 8192)));
  const std::string color_by =
      node.choice("color_by", "compartment", {"compartment", "pressure", "velocity"});
  s.color_by = color_by == "pressure"   ? ColorBy::pressure
               : color_by == "velocity" ? ColorBy::velocity
                                        : ColorBy::compartment;
  if (node.has("region") && node.raw("region").is_array()) {
    const auto box = node.numbers("region", {}, 4);
    if (!(box[2] > box[0]) || !(box[3] > box[1])) {
      throw ConfigError(node.path() + "/region",
                        "expected [xmin, ymin, xmax, ymax] with xmax > xmin and ymax > ymin");
    }
    s.region_mode = FrameStyle::Region::fixed;
    s.region = {box[0], box[1], box[2], box[3]};
  } else {
    const std::string region = node.choice("region", "auto", {"auto", "tank"});
    s.region_mode = region == "tank" ? FrameStyle::Region::tank : FrameStyle::Region::automatic;
  }
  s.point_size = node.number("point_size", 0.0, Range::closed(0.0, 64.0));
  // 3-D: below the oblique view, the spanwise section at mid-chord (2-D runs ignore it).
  s.section = node.boolean("section", false);
  if (node.has("color_range")) {
    const auto range = node.numbers("color_range", {}, 2);
    if (!(range[1] > range[0])) {
      throw ConfigError(node.path() + "/color_range", "expected [low, high] with high > low");
    }
    s.color_range = std::array<double, 2>{range[0], range[1]};
  }
  f.movie = node.boolean("movie", f.movie);
  f.movie_fps = static_cast<int>(node.integer("movie_fps", f.movie_fps, Range::closed(1, 120)));
  node.finish();
  return f;
}

VtuSettings parse_vtu(ConfigNode node) {
  VtuSettings v;
  v.every = node.number("every", v.every, Range::non_negative());
  v.compressor = node.choice("compressor", "zlib", {"zlib", "lz4"}) == "lz4" ? Compressor::lz4
                                                                             : Compressor::zlib;
  node.finish();
  return v;
}

PlotSettings parse_plots(ConfigNode node) {
  PlotSettings p;
  p.pressures = node.boolean("pressures", p.pressures);
  p.analytic_check = node.boolean("analytic_check", p.analytic_check);
  p.size.width = static_cast<int>(node.integer("width", p.size.width, Range::closed(200, 8192)));
  p.size.height = static_cast<int>(node.integer("height", p.size.height, Range::closed(200, 8192)));
  node.finish();
  return p;
}

std::string per_item(double total_ms, long long count) {
  char text[48];
  std::snprintf(text, sizeof text, "%.1f ms",
                count > 0 ? total_ms / static_cast<double>(count) : 0.0);
  return text;
}

}  // namespace

OutputPlan OutputPlan::parse(ConfigNode& output) {
  OutputPlan plan;
  if (output.has("frames")) plan.frames = parse_frames(output.child("frames"));
  if (output.has("vtu")) plan.vtu = parse_vtu(output.child("vtu"));
  if (output.has("plots")) plan.plots = parse_plots(output.child("plots"));
  return plan;
}

std::vector<ScheduledObserver> OutputPlan::make_observers(const std::filesystem::path& out_dir,
                                                          const Communicator* ranks) {
  std::vector<ScheduledObserver> observers;
  if (!timings_) timings_ = std::make_shared<OutputTimings>();
  vtu_pieces_ = ranks ? ranks->size() : 1;
  if (vtu) {
    observers.push_back(
        {std::make_unique<VtuObserver>(out_dir, vtu->compressor, vtu->every, timings_, ranks),
         PeriodicTrigger(vtu->every)});
  }
  if (ranks && ranks->rank() != 0) return observers;  // frames are drawn from the gathered state
  if (frames) {
    if (!context_) {
      context_ = std::make_shared<OffscreenContext>(frames->style.width, frames->style.height);
    }
    observers.push_back(
        {std::make_unique<FrameObserver>(context_, frames->style, out_dir, timings_),
         PeriodicTrigger(frames->every)});
  }
  return observers;
}

std::vector<std::string> OutputPlan::finish_run(const std::filesystem::path& out_dir) {
  std::vector<std::string> report;
  if (timings_ && timings_->vtu_files > 0) {
    const std::string series = vtu_pieces_ > 1 ? " particles_NNNNN.pvtu files of " +
                                                     std::to_string(vtu_pieces_) +
                                                     " pieces (particles_NNNNN_R.vtu, one per rank)"
                                               : " particles_NNNNN.vtu files";
    report.push_back("vtu: " + std::to_string(timings_->vtu_files) + series +
                     ", walls.vtu, particles.pvd (" +
                     per_item(timings_->vtu_ms, timings_->vtu_files) + " per file)");
  }
  if (timings_ && timings_->frames > 0) {
    report.push_back("frames: " + std::to_string(timings_->frames) + " frame_NNNNN.png (render " +
                     per_item(timings_->render_ms, timings_->frames) + ", PNG write " +
                     per_item(timings_->png_ms, timings_->frames) + " per frame)");
  }
  if (frames && frames->movie) report.push_back(assemble_movie(out_dir, frames->movie_fps));
  if (plots) {
    struct Job {
      bool wanted;
      const char* csv;
      const char* png;
      void (*draw)(OffscreenContext&, const CsvTable&, const std::filesystem::path&, PlotSize);
      PlotSize size;
    };
    const PlotSize wide{plots->size.width, plots->size.height * 2 / 3};  // one panel only
    for (const Job& job : {Job{plots->pressures, "pressures.csv", "pressure_histories.png",
                               &plot_pressure_histories, plots->size},
                           Job{plots->analytic_check, "analytic_check.csv", "analytic_check.png",
                               &plot_analytic_check, wide}}) {
      if (!job.wanted) continue;
      const auto csv = out_dir / job.csv;
      if (!std::filesystem::exists(csv)) {
        report.push_back(std::string("plots: skipped ") + job.png + " (no " + job.csv + ")");
        continue;
      }
      try {
        const CsvTable table = read_csv(csv);
        // A run stopped before its first samples (or during an unrecorded settle) has no
        // line to draw; VTK would only complain.
        if (table.columns.empty() || table.columns.front().size() < 2) {
          report.push_back(std::string("plots: skipped ") + job.png + " (fewer than 2 rows in " +
                           job.csv + ")");
          continue;
        }
        if (!context_)
          context_ = std::make_shared<OffscreenContext>(plots->size.width, plots->size.height);
        job.draw(*context_, table, out_dir / job.png, job.size);
        report.push_back(std::string("plots: wrote ") + job.png);
      } catch (const std::exception& e) {
        report.push_back(std::string("plots: could not draw ") + job.png + ": " + e.what());
      }
    }
  }
  return report;
}

}  // namespace sloshsph::viz
