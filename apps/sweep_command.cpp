// `sloshsph sweep`: one `sloshsph run` per fill level (settle, then gust), each in its own
// folder, several at once if asked; then the peak skin pressures of all levels in sweep.csv and
// the worst case in sweep.md. Levels whose summary says finished are skipped and levels with a
// checkpoint continue from it, so running the same command again resumes an interrupted sweep.
#include "child_runs.hpp"
#include "commands.hpp"
#include "sloshsph/output_file.hpp"

#ifdef SLOSHSPH_HAVE_VIZ
#include "sloshsph/viz/offscreen_context.hpp"
#include "sloshsph/viz/plots.hpp"
#endif

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace sloshsph::app {
namespace {

namespace fs = std::filesystem;

struct SweepArguments {
  BatchOptions batch;
  std::string fill_list;
};

SweepArguments parse_arguments(const std::vector<std::string>& args) {
  SweepArguments a;
  for (ArgumentCursor c(args); c.next();) {
    if (c.current() == "--fill") {
      a.fill_list = c.value();
    } else {
      take_batch_argument(c, a.batch);
    }
  }
  if (a.batch.case_file.empty() || a.fill_list.empty()) {
    throw ConfigError(
        "sweep",
        "expects a case file and fill levels: sloshsph sweep CASE.json --fill 0.2:0.9:0.1");
  }
  return a;
}

double parse_fraction(const std::string& text) {
  std::size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !(value > 0.0 && value <= 1.0)) {
    throw ConfigError("--fill", "\"" + text + "\" is not a fill fraction in (0, 1]");
  }
  return value;
}

// "start:stop:step" (stop included when the steps reach it) or "a,b,c".
std::vector<double> parse_fill_levels(const std::string& text) {
  std::vector<double> levels;
  if (text.find(':') != std::string::npos) {
    std::vector<std::string> parts;
    std::stringstream s(text);
    for (std::string part; std::getline(s, part, ':');) parts.push_back(part);
    if (parts.size() != 3)
      throw ConfigError("--fill", "expected start:stop:step, got \"" + text + "\"");
    const double start = parse_fraction(parts[0]), stop = parse_fraction(parts[1]);
    const double step = std::stod(parts[2]);
    if (!(step > 0.0) || stop < start)
      throw ConfigError("--fill", "expected start <= stop and step > 0 in \"" + text + "\"");
    const auto count = static_cast<long>(std::floor((stop - start) / step + 1e-9)) + 1;
    // Levels from the index, not by repeated addition: 0.1 + 0.1 + 0.1 is not 0.3.
    for (long k = 0; k < count; ++k)
      levels.push_back(std::round((start + static_cast<double>(k) * step) * 1e9) / 1e9);
  } else {
    std::stringstream s(text);
    for (std::string part; std::getline(s, part, ',');) levels.push_back(parse_fraction(part));
  }
  if (levels.empty()) throw ConfigError("--fill", "no fill levels in \"" + text + "\"");
  std::sort(levels.begin(), levels.end());
  levels.erase(std::unique(levels.begin(), levels.end()), levels.end());
  return levels;
}

// Two decimals unless the levels need more to be told apart ("0.30", "0.325").
std::string format_fill(double fill, const std::vector<double>& all) {
  int decimals = 2;
  for (const double f : all) {
    while (decimals < 9 &&
           std::abs(std::round(f * std::pow(10.0, decimals)) / std::pow(10.0, decimals) - f) >
               1e-9) {
      ++decimals;
    }
  }
  char text[32];
  std::snprintf(text, sizeof text, "%.*f", decimals, fill);
  return text;
}

struct SweepRow {
  std::string fill, compartment, skin;
  double peak = 0.0, time = 0.0, fill_at_gust_start = std::nan("");
};

std::vector<SweepRow> rows_of(const ChildRun& level) {
  std::vector<SweepRow> rows;
  if (!level.summary || !level.summary->contains("peak_skin_pressure")) return rows;
  const Json& s = *level.summary;
  Json fill_at_start = Json::object();
  if (s.contains("phases") && !s["phases"].empty())
    fill_at_start = s["phases"][0].value("fill_fraction_at_end", Json::object());
  for (const auto& [name, peak] : s["peak_skin_pressure"].items()) {
    SweepRow row;
    row.fill = level.label;
    const auto split = name.rfind('_');
    row.compartment = split == std::string::npos ? name : name.substr(0, split);
    row.skin = split == std::string::npos ? "" : name.substr(split + 1);
    row.peak = peak.value("peak_pressure_pa", 0.0);
    row.time = peak.value("time_s", 0.0);
    if (fill_at_start.contains(row.compartment))
      row.fill_at_gust_start = fill_at_start[row.compartment].get<double>();
    rows.push_back(row);
  }
  return rows;
}

void write_outputs(const fs::path& out, const std::string& case_file,
                   const std::vector<ChildRun>& levels) {
  std::vector<SweepRow> rows;
  for (const auto& level : levels) {
    if (!level.done()) continue;
    for (auto& row : rows_of(level)) rows.push_back(row);
  }
  {
    std::ostringstream csv;
    csv.precision(9);
    csv << "fill,compartment,skin,peak_pressure_pa,time_s,compartment_fill_at_gust_start\n";
    for (const auto& r : rows) {
      csv << r.fill << ',' << r.compartment << ',' << r.skin << ',' << r.peak << ',' << r.time
          << ',' << r.fill_at_gust_start << '\n';
    }
    write_file_atomically(out / "sweep.csv", csv.str());
  }
#ifdef SLOSHSPH_HAVE_VIZ
  // Peak |pressure| of either skin against fill level, one curve per compartment.
  try {
    std::map<std::string, std::map<double, double>> peaks;
    for (const auto& r : rows) {
      double& peak = peaks[r.compartment][std::stod(r.fill)];
      peak = std::max(peak, std::abs(r.peak));
    }
    std::vector<viz::Curve> curves;
    for (const auto& [compartment, by_fill] : peaks) {
      viz::Curve curve{compartment, {}, {}};
      for (const auto& [fill, peak] : by_fill) {
        curve.x.push_back(fill);
        curve.y.push_back(peak);
      }
      curves.push_back(curve);
    }
    if (!curves.empty()) {
      viz::OffscreenContext context(1200, 800);
      viz::plot_curves(
          context, curves,
          {"Peak skin pressure against fill level", "fill fraction", "peak |pressure| [Pa]"},
          out / "sweep_peaks.png");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "warning: sweep_peaks.png not drawn: %s\n", e.what());
  }
#endif
  const SweepRow* worst = nullptr;
  for (const auto& r : rows) {
    if (!worst || std::abs(r.peak) > std::abs(worst->peak)) worst = &r;
  }
  std::ostringstream md;
  md << "# Fill-level sweep of " << case_file << "\n\n";
  if (worst) {
    std::printf("worst case: fill %s, compartment %s, skin %s: peak %.1f Pa at t = %.3f s\n",
                worst->fill.c_str(), worst->compartment.c_str(), worst->skin.c_str(), worst->peak,
                worst->time);
    md << "**Worst case:** fill " << worst->fill << ", compartment " << worst->compartment
       << ", skin " << worst->skin << ": peak skin pressure " << worst->peak
       << " Pa at t = " << worst->time << " s (largest |peak|).\n\n";
  } else {
    std::printf("no finished level has skin pressures\n");
    md << "No finished level has skin pressures.\n\n";
  }
  md << "| fill | status | folder |\n|---|---|---|\n";
  for (const auto& level : levels) {
    md << "| " << level.label << " | " << level.state << " | "
       << level.directory.filename().string() << " |\n";
  }
  // Largest |peak| over both skins per compartment and fill: the data of a peak-vs-fill plot.
  std::map<std::string, std::map<std::string, double>> by_compartment;
  for (const auto& r : rows) {
    double& cell = by_compartment[r.compartment][r.fill];
    if (std::abs(r.peak) > std::abs(cell)) cell = r.peak;
  }
  if (!by_compartment.empty()) {
    md << "\nLargest |peak skin pressure| (Pa, signed) per compartment:\n\n| compartment |";
    for (const auto& level : levels) md << ' ' << level.label << " |";
    md << "\n|---|";
    for (std::size_t i = 0; i < levels.size(); ++i) md << "---|";
    md << '\n';
    for (const auto& [compartment, fills] : by_compartment) {
      md << "| " << compartment << " |";
      for (const auto& level : levels) {
        const auto it = fills.find(level.label);
        char cell[32] = "";
        if (it != fills.end()) std::snprintf(cell, sizeof cell, "%.0f", it->second);
        md << ' ' << cell << " |";
      }
      md << '\n';
    }
  }
  write_file_atomically(out / "sweep.md", md.str());
}

}  // namespace

int sweep_command(const std::vector<std::string>& args) {
  SweepArguments arguments;
  std::vector<ChildRun> levels;
  fs::path out;
  try {
    arguments = parse_arguments(args);
    const std::vector<double> fills = parse_fill_levels(arguments.fill_list);
    // Validate the case once up front (with the first level) rather than once per process.
    const CaseSpec spec =
        check_case(arguments.batch, {"fill.fraction=" + format_fill(fills.front(), fills)});
    out = arguments.batch.out ? *arguments.batch.out : fs::path("runs") / (spec.name + "_sweep");
    for (const double f : fills) {
      ChildRun level;
      level.label = format_fill(f, fills);
      level.title = "fill " + level.label;
      level.directory = out / ("fill_" + level.label);
      level.overrides = {"fill.fraction=" + level.label};
      level.expected_cost = f;  // the particle count; the steps hardly depend on the fill
      levels.push_back(level);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }

  run_children(arguments.batch, out,
               "sweep of " + arguments.batch.case_file + " over " + std::to_string(levels.size()) +
                   " fill levels",
               levels);
  write_outputs(out, arguments.batch.case_file, levels);
  std::printf("sweep outputs: %s, %s\n", (out / "sweep.csv").string().c_str(),
              (out / "sweep.md").string().c_str());
  return batch_exit_status("sweep", levels);
}

}  // namespace sloshsph::app
