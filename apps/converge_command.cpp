// `sloshsph converge`: the user's case at each setting of dx (and of c0), each a `sloshsph run`
// in its own folder, run and resumed as `sweep` runs its levels; then each skin's peak load, its
// difference to the finest setting and the observed order of convergence, with the runs' wall
// times, in converge.csv and converge.md, and the error against wall time in converge.png.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <sstream>

#include "child_runs.hpp"
#include "commands.hpp"
#include "sloshsph/output_file.hpp"
#include "sloshsph/validation.hpp"

#ifdef SLOSHSPH_HAVE_VIZ
#include "sloshsph/viz/offscreen_context.hpp"
#include "sloshsph/viz/plots.hpp"
#endif

namespace sloshsph::app {
namespace {

namespace fs = std::filesystem;

struct ConvergeArguments {
  BatchOptions batch;
  std::optional<std::string> dx_list, c0_list;
};

ConvergeArguments parse_arguments(const std::vector<std::string>& args) {
  ConvergeArguments a;
  for (ArgumentCursor c(args); c.next();) {
    if (c.current() == "--dx") {
      a.dx_list = c.value();
    } else if (c.current() == "--c0") {
      a.c0_list = c.value();
    } else {
      take_batch_argument(c, a.batch);
    }
  }
  if (a.batch.case_file.empty() || !a.dx_list) {
    throw ConfigError("converge",
                      "expects a case file and particle spacings: sloshsph converge CASE.json "
                      "--dx 0.04,0.03,0.02");
  }
  return a;
}

// Shortest text that reads back as the same number ("0.03", "40"): labels and folder names.
std::string number_text(double value) {
  char text[32];
  const auto end = std::to_chars(text, text + sizeof text, value).ptr;
  return {text, end};
}

// "a,b,c": positive numbers, each given once.
std::vector<double> parse_positive_list(const std::string& text, const std::string& option) {
  std::vector<double> values;
  std::stringstream s(text);
  for (std::string part; std::getline(s, part, ',');) {
    double value = 0.0;
    const auto [end, error] = std::from_chars(part.data(), part.data() + part.size(), value);
    if (part.empty() || error != std::errc() || end != part.data() + part.size()) {
      throw ConfigError(option, "expected a list of numbers a,b,c, got \"" + text + "\"");
    }
    if (!(value > 0.0) || !std::isfinite(value)) {
      throw ConfigError(option, "\"" + part + "\" is not a positive number");
    }
    if (std::find(values.begin(), values.end(), value) != values.end()) {
      throw ConfigError(option, number_text(value) + " is given twice");
    }
    values.push_back(value);
  }
  if (values.empty() || text.back() == ',') {
    throw ConfigError(option, "expected a list of numbers a,b,c, got \"" + text + "\"");
  }
  return values;
}

struct Setting {
  double dx = 0.0;
  double c0 = std::nan("");  // NaN: the case's own sound speeds
  std::vector<ColumnPeak> peaks;
  double wall = std::nan("");
  // Against the finest setting: per skin (index of peaks), and over all skins.
  std::vector<double> difference, relative;
  double max_relative = std::nan(""), rms_relative = std::nan("");
  std::vector<double> order;  // per skin; empty when no three-dx sequence ends here
  std::string order_from;     // "dx 0.04, 0.03, 0.02" for the order's column
};

bool same_c0(double a, double b) {
  return a == b || (std::isnan(a) && std::isnan(b));
}

// The runs' overrides: dx, c0 (no changes) for each phase whose loads are recorded, and skin
// pressures where the case records none. A phase that records nothing (a settle) keeps the
// case's own sound speed: it only prepares the still state every setting starts from, and at
// the study's c0 it would cost as many more steps as the loads' phases.
std::vector<std::string> setting_overrides(const Setting& s, const Json& document,
                                           const std::vector<bool>& recorded) {
  std::vector<std::string> overrides = {"resolution.dx=" + number_text(s.dx)};
  if (!std::isnan(s.c0)) {
    const std::string c0 = number_text(s.c0);
    const bool all = std::find(recorded.begin(), recorded.end(), false) == recorded.end();
    if (all) overrides.push_back("sound_speed.c0=" + c0);
    for (std::size_t p = 0; p < recorded.size(); ++p) {
      if (recorded[p])
        overrides.push_back("phases." + std::to_string(p) + ".sound_speed={\"c0\":" + c0 + "}");
    }
  }
  const bool pressures = document.contains("output") && document["output"].is_object() &&
                         document["output"].contains("pressures");
  if (!pressures) overrides.push_back("output.pressures={}");
  return overrides;
}

std::string title_of(const Setting& s) {
  return "dx " + number_text(s.dx) + (std::isnan(s.c0) ? "" : ", c0 " + number_text(s.c0));
}

std::string folder_of(const Setting& s) {
  return "dx_" + number_text(s.dx) + (std::isnan(s.c0) ? "" : "_c0_" + number_text(s.c0));
}

// Differences to the finest setting (smallest dx, then largest c0, of those with peaks), and the
// observed order of each run of three successive dx at one c0. Returns the finest's index.
std::optional<std::size_t> compare(std::vector<Setting>& settings) {
  std::optional<std::size_t> finest;
  for (std::size_t i = 0; i < settings.size(); ++i) {
    if (settings[i].peaks.empty()) continue;
    const Setting& f = settings[finest.value_or(i)];
    const Setting& s = settings[i];
    if (!finest || s.dx < f.dx || (s.dx == f.dx && s.c0 > f.c0)) finest = i;
  }
  if (!finest) return finest;
  const std::vector<ColumnPeak>& reference = settings[*finest].peaks;
  for (Setting& s : settings) {
    if (s.peaks.size() != reference.size()) {
      s.peaks.clear();  // another tank: nothing to compare
      continue;
    }
    double squares = 0.0, reference_squares = 0.0, largest = 0.0, largest_reference = 0.0;
    for (std::size_t k = 0; k < reference.size(); ++k) {
      const double d = s.peaks[k].peak - reference[k].peak;
      s.difference.push_back(d);
      s.relative.push_back(reference[k].peak > 0.0 ? d / reference[k].peak : std::nan(""));
      squares += d * d;
      reference_squares += reference[k].peak * reference[k].peak;
      largest = std::max(largest, std::abs(d));
      largest_reference = std::max(largest_reference, reference[k].peak);
    }
    // Over the skins, against the largest and the RMS peak: a dry skin's tiny peak would
    // otherwise dominate.
    if (largest_reference > 0.0) {
      s.max_relative = largest / largest_reference;
      s.rms_relative = std::sqrt(squares / reference_squares);
    }
  }
  // Settings come in order of c0, then of decreasing dx.
  for (std::size_t i = 2; i < settings.size(); ++i) {
    Setting &s1 = settings[i - 2], &s2 = settings[i - 1], &s3 = settings[i];
    if (!same_c0(s1.c0, s3.c0) || s1.peaks.empty() || s2.peaks.empty() || s3.peaks.empty())
      continue;
    for (std::size_t k = 0; k < s3.peaks.size(); ++k) {
      s3.order.push_back(observed_order(s1.peaks[k].peak, s2.peaks[k].peak, s3.peaks[k].peak, s1.dx,
                                        s2.dx, s3.dx));
    }
    s3.order_from = "dx " + number_text(s1.dx) + ", " + number_text(s2.dx) + ", " +
                    number_text(s3.dx) + (std::isnan(s3.c0) ? "" : ", c0 " + number_text(s3.c0));
  }
  return finest;
}

// A cell of the tables: the number, or text where it is not one.
std::string cell(double value, const char* format, const char* otherwise = "n/a") {
  if (!std::isfinite(value)) return otherwise;
  char text[48];
  std::snprintf(text, sizeof text, format, value);
  return text;
}

void write_csv(const fs::path& file, const std::vector<Setting>& settings,
               const std::vector<ChildRun>& runs) {
  std::ostringstream csv;
  csv.precision(9);
  csv << "setting,dx,c0,skin,peak_pa,peak_time_s,wall_s,difference_pa,relative_difference,"
         "observed_order\n";
  for (std::size_t i = 0; i < settings.size(); ++i) {
    const Setting& s = settings[i];
    for (std::size_t k = 0; k < s.peaks.size(); ++k) {
      csv << runs[i].directory.filename().string() << ',' << number_text(s.dx) << ','
          << (std::isnan(s.c0) ? "" : number_text(s.c0)) << ',' << s.peaks[k].name << ','
          << s.peaks[k].peak << ',' << s.peaks[k].time << ',' << s.wall << ',' << s.difference[k]
          << ',' << cell(s.relative[k], "%.9g") << ','
          << (s.order.empty() ? "" : cell(s.order[k], "%.6g")) << '\n';
    }
  }
  write_file_atomically(file, csv.str());
}

void write_markdown(const fs::path& file, const std::string& case_file, double pressures_every,
                    const std::vector<Setting>& settings, const std::vector<ChildRun>& runs,
                    std::optional<std::size_t> finest) {
  std::ostringstream md;
  md << "# Convergence of " << case_file << "\n\n";
  md << "Peak load: each skin's largest |mean pressure| over time in pressures.csv (sampled every "
     << pressures_every << " s). ";
  if (!finest) {
    md << "No finished setting has skin pressures.\n\n";
  } else {
    md << "Differences are to the finest setting, " << runs[*finest].title
       << " (smallest dx, then largest c0). Over all skins: the largest difference over the "
          "largest peak (max), and the RMS difference over the RMS peak (RMS). The observed "
          "order p of three successive dx h1 > h2 > h3 at one c0 solves (f1 - f2) / (f2 - f3) = "
          "(h1^p - h2^p) / (h2^p - h3^p) (ln((f1 - f2) / (f2 - f3)) / ln r for a constant ratio "
          "r); n/a where the three peaks are not monotone.\n\n";
  }
  md << "| setting | status | wall (s) | fluid particles | steps | max difference | RMS "
        "difference | folder |\n|---|---|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < settings.size(); ++i) {
    const Setting& s = settings[i];
    const Json summary = runs[i].summary.value_or(Json::object());
    auto count = [&](const char* key) {
      return summary.contains(key) ? summary[key].dump() : std::string();
    };
    md << "| " << runs[i].title << " | " << runs[i].state << " | " << cell(s.wall, "%.3g", "")
       << " | " << count("fluid_particles") << " | " << count("steps") << " | "
       << cell(100.0 * s.max_relative, "%.2f %%", "") << " | "
       << cell(100.0 * s.rms_relative, "%.2f %%", "") << " | "
       << runs[i].directory.filename().string() << " |\n";
  }
  if (!finest) return;

  std::vector<std::size_t> shown;    // settings with peaks, as columns
  std::vector<std::size_t> ordered;  // those whose order is given in a column
  for (std::size_t i = 0; i < settings.size(); ++i) {
    if (settings[i].peaks.empty()) continue;
    shown.push_back(i);
    if (settings[i].order.empty()) continue;
    // One order column per c0: its finest three dx.
    const auto same = std::find_if(ordered.begin(), ordered.end(), [&](std::size_t j) {
      return same_c0(settings[j].c0, settings[i].c0);
    });
    if (same != ordered.end()) {
      *same = i;
    } else {
      ordered.push_back(i);
    }
  }
  auto header = [&](const std::string& first, bool orders) {
    md << "| " << first << " |";
    for (const std::size_t i : shown) md << ' ' << runs[i].title << " |";
    if (orders)
      for (const std::size_t i : ordered) md << " p (" << settings[i].order_from << ") |";
    md << "\n|---|";
    for (std::size_t n = 0; n < shown.size() + (orders ? ordered.size() : 0); ++n) md << "---|";
    md << '\n';
  };
  const std::vector<ColumnPeak>& reference = settings[*finest].peaks;
  // Skins that stay dry at every setting (peak 0: the fuel never reaches them) are only named.
  std::vector<std::size_t> wet;
  std::string dry;
  for (std::size_t k = 0; k < reference.size(); ++k) {
    const bool any = std::any_of(shown.begin(), shown.end(),
                                 [&](std::size_t i) { return settings[i].peaks[k].peak > 0.0; });
    if (any) {
      wet.push_back(k);
    } else {
      dry += (dry.empty() ? "" : ", ") + reference[k].name;
    }
  }
  md << "\n## Peak |pressure| (Pa) per skin, and its difference to the finest setting\n\n";
  header("skin", true);
  for (const std::size_t k : wet) {
    md << "| " << reference[k].name << " |";
    for (const std::size_t i : shown) {
      const Setting& s = settings[i];
      md << ' ' << cell(s.peaks[k].peak, "%.1f");
      if (i != *finest) md << " (" << cell(100.0 * s.relative[k], "%+.2f %%") << ')';
      md << " |";
    }
    for (const std::size_t i : ordered) md << ' ' << cell(settings[i].order[k], "%.2f") << " |";
    md << '\n';
  }
  md << "| **wall time (s)** |";
  for (const std::size_t i : shown) md << ' ' << cell(settings[i].wall, "%.3g") << " |";
  for (std::size_t n = 0; n < ordered.size(); ++n) md << " |";
  md << "\n| **max difference** |";
  for (const std::size_t i : shown)
    md << ' ' << cell(100.0 * settings[i].max_relative, "%.2f %%") << " |";
  for (std::size_t n = 0; n < ordered.size(); ++n) md << " |";
  md << '\n';
  if (!dry.empty()) md << "\nDry at every setting (peak 0): " << dry << ".\n";
  md << "\n## Time of the peak (s)\n\n";
  header("skin", false);
  for (const std::size_t k : wet) {
    md << "| " << reference[k].name << " |";
    for (const std::size_t i : shown) md << ' ' << cell(settings[i].peaks[k].time, "%.3f") << " |";
    md << '\n';
  }
  write_file_atomically(file, md.str());
}

#ifdef SLOSHSPH_HAVE_VIZ
// The RMS difference to the finest setting against wall time, one curve per c0.
void draw_error_vs_runtime(const fs::path& png, const std::vector<Setting>& settings) {
  std::vector<viz::Curve> curves;
  for (const Setting& s : settings) {
    if (!(s.rms_relative > 0.0) || !(s.wall > 0.0)) continue;  // the finest, and failed runs
    const std::string name = std::isnan(s.c0) ? "dx (case c0)" : "c0 " + number_text(s.c0);
    auto curve = std::find_if(curves.begin(), curves.end(),
                              [&](const viz::Curve& c) { return c.name == name; });
    if (curve == curves.end()) curve = curves.insert(curves.end(), viz::Curve{name, {}, {}});
    curve->x.push_back(s.wall);
    curve->y.push_back(s.rms_relative);
  }
  if (curves.empty()) return;
  try {
    viz::OffscreenContext context(1200, 800);
    viz::plot_error_vs_runtime(context, curves, png, {1200, 800},
                               "RMS peak skin load difference to the finest");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "warning: %s not drawn: %s\n", png.filename().string().c_str(), e.what());
  }
}
#endif

}  // namespace

int converge_command(const std::vector<std::string>& args) {
  ConvergeArguments arguments;
  std::vector<Setting> settings;
  std::vector<ChildRun> runs;
  fs::path out;
  double pressures_every = 0.0;
  try {
    arguments = parse_arguments(args);
    std::vector<double> dxs = parse_positive_list(*arguments.dx_list, "--dx");
    std::vector<double> c0s = {std::nan("")};
    if (arguments.c0_list) c0s = parse_positive_list(*arguments.c0_list, "--c0");
    std::sort(dxs.begin(), dxs.end(), std::greater<>());
    std::sort(c0s.begin(), c0s.end());
    const Json document = case_document(arguments.batch);
    std::vector<bool> recorded;
    const CaseSpec base = check_case(arguments.batch, {});
    for (const PhaseSpec& phase : base.phases) recorded.push_back(phase.record);
    // The settings at one dx differ only in the recorded phases' c0, so a first phase that is a
    // settle recording nothing is the same for all of them, bit for bit: the dearest (largest
    // c0, which starts first) settles and the others start from its settled.h5.
    const bool shared_settle = arguments.c0_list && base.phases.size() > 1 &&
                               base.phases[0].name == "settle" && !recorded[0];
    for (const double c0 : c0s) {
      for (const double dx : dxs) {
        Setting s;
        s.dx = dx;
        s.c0 = c0;
        settings.push_back(s);
      }
    }
    for (const Setting& s : settings) {
      ChildRun run;
      run.title = title_of(s);
      run.label = run.title;
      run.overrides = setting_overrides(s, document, recorded);
      // 2-D: particles go as dx^-2 and the acoustic time step's count as c0 / dx.
      run.expected_cost = (std::isnan(s.c0) ? 1.0 : s.c0) / (s.dx * s.dx * s.dx);
      // Each setting is checked up front, as its run will read it: a dx the geometry cannot
      // take stops the study before any run starts.
      CaseSpec spec;
      try {
        spec = check_case(arguments.batch, run.overrides);
      } catch (const ConfigError& e) {
        throw ConfigError(run.title, e.what());
      }
      if (out.empty()) {
        out = arguments.batch.out ? *arguments.batch.out
                                  : fs::path("runs") / (spec.name + "_converge");
        pressures_every = spec.output.pressures_every;
      }
      run.directory = out / folder_of(s);
      runs.push_back(run);
    }
    if (shared_settle) {
      for (std::size_t i = 0; i < settings.size(); ++i) {
        std::optional<std::size_t> settler;
        for (std::size_t j = 0; j < settings.size(); ++j) {
          if (settings[j].dx == settings[i].dx &&
              (!settler || settings[j].c0 > settings[*settler].c0))
            settler = j;
        }
        if (*settler != i) runs[i].settles_with = settler;
      }
      std::printf(
          "the settings at each dx share one settle: the largest c0 settles, the others "
          "start from its settled.h5\n");
    }
    if (!document.contains("output") || !document["output"].contains("pressures")) {
      std::printf(
          "the case records no skin pressures: its runs add output.pressures (every %g s)\n",
          pressures_every);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }

  run_children(arguments.batch, out,
               "convergence study of " + arguments.batch.case_file + " over " +
                   std::to_string(runs.size()) + " settings",
               runs);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (!runs[i].done()) continue;
    Setting& s = settings[i];
    s.wall = runs[i].summary->value("wall_seconds", std::nan(""));
    try {
      s.peaks = column_peaks(runs[i].directory / "pressures.csv");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "warning: %s: %s\n", runs[i].title.c_str(), e.what());
    }
    if (s.peaks.empty()) {
      std::fprintf(stderr, "warning: %s: no skin pressures recorded (does a phase record?)\n",
                   runs[i].title.c_str());
    }
  }
  const std::optional<std::size_t> finest = compare(settings);
  if (finest && *finest + 1 != settings.size()) {  // the last setting is the finest asked for
    std::fprintf(stderr,
                 "warning: the finest setting, %s, has no skin pressures (%s): differences are "
                 "to %s\n",
                 runs.back().title.c_str(), runs.back().state.c_str(), runs[*finest].title.c_str());
  }
  write_csv(out / "converge.csv", settings, runs);
  write_markdown(out / "converge.md", arguments.batch.case_file, pressures_every, settings, runs,
                 finest);
  std::string outputs = (out / "converge.csv").string() + ", " + (out / "converge.md").string();
#ifdef SLOSHSPH_HAVE_VIZ
  fs::remove(out / "converge.png");  // not left from an earlier call when nothing is drawn now
  draw_error_vs_runtime(out / "converge.png", settings);
  if (fs::exists(out / "converge.png")) outputs += ", " + (out / "converge.png").string();
#endif
  for (std::size_t i = 0; i < settings.size(); ++i) {
    const Setting& s = settings[i];
    if (s.peaks.empty()) continue;
    std::printf("  %-16s wall %8.1f s, difference to finest: max %s, RMS %s\n",
                runs[i].title.c_str(), s.wall, cell(100.0 * s.max_relative, "%.2f %%").c_str(),
                cell(100.0 * s.rms_relative, "%.2f %%").c_str());
  }
  std::printf("converge outputs: %s\n", outputs.c_str());
  const int status = batch_exit_status("converge", runs);
  if (status == 0 && !finest) {
    std::fprintf(stderr, "error: no finished setting has skin pressures\n");
    return 1;
  }
  return status;
}

}  // namespace sloshsph::app
