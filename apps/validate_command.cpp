// `sloshsph validate`: runs the validation cases at several resolutions (error against an
// analytic reference and wall time) and the stress cases (stability), and reports both.
#include "arguments.hpp"
#include "build_info.hpp"
#include "case_lookup.hpp"
#include "commands.hpp"
#include "sloshsph/case.hpp"
#include "sloshsph/guard.hpp"
#include "sloshsph/output_file.hpp"
#include "sloshsph/run.hpp"
#include "sloshsph/validation.hpp"

#ifdef SLOSHSPH_HAVE_VIZ
#include "sloshsph/viz/offscreen_context.hpp"
#include "sloshsph/viz/plots.hpp"
#endif

#include <omp.h>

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

struct ValidateArguments {
  bool quick = false;
  std::string suite = "all";
  fs::path cases = shipped_cases_dir();
  fs::path out = "runs/validate";
  std::string only;
  std::vector<std::string> skip;  // case names left out
  int threads = 0;
};

struct Row {
  std::string suite, name, metric, status;
  double dx = 0.0, wall = 0.0, bound = 0.0;
  std::size_t particles = 0;
  ValidationOutcome outcome;
  double max_compression = 0.0, min_dt = 0.0;
  // Where the guard stopped the run (stop_quantity empty: it finished).
  std::string stop_quantity, stop_phase;
  double stop_time = 0.0;
};

// Empty if the run ended as expected; else what was expected and what happened, in words.
std::string outcome_mismatch(const ExpectedOutcome& expect, const Row& row) {
  const bool finished = row.status == "finished";
  char happened[160];
  std::snprintf(happened, sizeof happened, "the guard stopped it (%s) in %s at t = %.4g s",
                row.stop_quantity.c_str(), row.stop_phase.c_str(), row.stop_time);
  if (expect.finishes()) return finished ? "" : std::string("expected to finish; ") + happened;
  char expected[160];
  std::snprintf(expected, sizeof expected, "expected a guard stop (%s) in %s at t >= %.4g s; ",
                expect.guard_stop.c_str(), expect.phase.c_str(), expect.after);
  if (finished) return std::string(expected) + "it finished";
  const bool as_expected = row.stop_quantity == expect.guard_stop &&
                           row.stop_phase == expect.phase && row.stop_time >= expect.after;
  return as_expected ? "" : std::string(expected) + happened;
}

ValidateArguments parse_arguments(const std::vector<std::string>& args) {
  ValidateArguments a;
  for (ArgumentCursor c(args); c.next();) {
    const std::string& arg = c.current();
    auto value = [&]() -> const std::string& { return c.value(); };
    if (arg == "--quick") {
      a.quick = true;
    } else if (arg == "--suite") {
      a.suite = value();
      if (a.suite != "all" && a.suite != "validation" && a.suite != "stress") {
        throw ConfigError("--suite", "expected all, validation or stress");
      }
    } else if (arg == "--cases") {
      a.cases = value();
    } else if (arg == "--out") {
      a.out = value();
    } else if (arg == "--only") {
      a.only = value();
    } else if (arg == "--skip") {
      std::stringstream list(value());
      std::string name;
      while (std::getline(list, name, ',')) a.skip.push_back(name);
    } else if (arg == "--threads") {
      a.threads = std::stoi(value());
    } else {
      throw ConfigError(arg, "unknown option (see sloshsph --help)");
    }
  }
  return a;
}

std::vector<fs::path> case_files(const fs::path& folder) {
  std::vector<fs::path> files;
  if (!fs::is_directory(folder)) return files;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (entry.path().extension() == ".json") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

template <class Run, class Evaluate>
void run_and_evaluate(const CaseSpec& spec, Run& run, const fs::path& directory, Row& row,
                      const Evaluate& evaluate);

Row run_one(const fs::path& file, const Json& document, const CaseSpec& base, double dx, bool quick,
            const fs::path& directory) {
  Json d = document;
  d["resolution"]["dx"] = dx;
  if (quick && base.validation.quick_duration > 0.0) {
    for (auto& phase : d["phases"]) {
      phase["duration"] = std::min(phase["duration"].get<double>(), base.validation.quick_duration);
    }
  }
  const CaseSpec spec = parse_case(d, file.parent_path());
  check_resources(spec, available_memory_bytes());
  Row row;
  row.suite = spec.validation.suite;
  row.name = spec.name;
  row.metric = spec.validation.metric;
  row.dx = dx;
  row.bound = spec.validation.bound;
  fs::create_directories(directory);
  write_file_atomically(directory / "resolved.json", spec.resolved.dump(2) + '\n');
  if (spec.validation.metric == "two_d_consistency") {
    // The 3-D run, then the same case as the 2-D section it extrudes, beside it.
    TankRun3 run(spec);
    run_and_evaluate(spec, run, directory, row, [&] {
      const fs::path section_dir = directory / "section_2d";
      fs::create_directories(section_dir);
      const CaseSpec section = parse_case(two_d_section_of(d), file.parent_path());
      write_file_atomically(section_dir / "resolved.json", section.resolved.dump(2) + '\n');
      TankRun section_run(section);
      attach_case_analyzers(section_run, section_dir);
      section_run.run();
      const Json section_summary = section_run.summary();
      write_file_atomically(section_dir / "summary.json", section_summary.dump(2) + '\n');
      ValidationOutcome outcome = compare_peak_loads(run.summary(), section_summary);
      outcome.particles_lost = particles_outside<3>(run.geometry(), run.state().fluid);
      return outcome;
    });
  } else if (spec.dimension == 3) {
    TankRun3 run(spec);
    run_and_evaluate(spec, run, directory, row,
                     [&] { return evaluate_validation(spec.validation.metric, run, directory); });
  } else {
    TankRun run(spec);
    const Point2 start = centroid(run.state().fluid);
    run_and_evaluate(spec, run, directory, row, [&] {
      return evaluate_validation(spec.validation.metric, start, run, directory);
    });
  }
  return row;
}

// Runs a validation case's run to its end or its guard stop and fills in the row.
template <class Run, class Evaluate>
void run_and_evaluate(const CaseSpec& spec, Run& run, const fs::path& directory, Row& row,
                      const Evaluate& evaluate) {
  attach_case_analyzers(run, directory);
  row.particles = run.state().fluid.size();
  row.status = "finished";
  try {
    run.run();
  } catch (const BlowUp& e) {
    row.status = std::string("blow-up: ") + e.what();
    row.stop_quantity = e.quantity();
    row.stop_phase = spec.phases[std::min(run.current_phase(), spec.phases.size() - 1)].name;
    row.stop_time = run.state().time;
  }
  const Json summary = run.summary();
  write_file_atomically(directory / "summary.json", summary.dump(2) + '\n');
  row.wall = summary["wall_seconds"].get<double>();
  row.max_compression = run.state().max_compression;
  row.min_dt = run.state().min_dt;
  row.outcome = evaluate();
}

// Observed order between successive resolutions, from the errors against the reference.
std::vector<double> convergence_orders(const std::vector<Row>& rows) {
  std::vector<double> orders;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    orders.push_back(order_from_errors(rows[i - 1].outcome.error, rows[i].outcome.error,
                                       rows[i - 1].dx, rows[i].dx));
  }
  return orders;
}

}  // namespace

int validate_command(const std::vector<std::string>& args) {
  ValidateArguments a;
  try {
    a = parse_arguments(args);
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  if (a.threads > 0) omp_set_num_threads(a.threads);
  std::vector<fs::path> files;
  for (const std::string suite : {"validation", "stress"}) {
    if (a.suite != "all" && a.suite != suite) continue;
    for (const auto& f : case_files(a.cases / suite)) {
      const bool skipped =
          std::find(a.skip.begin(), a.skip.end(), f.stem().string()) != a.skip.end();
      if (!skipped && (a.only.empty() || f.stem().string() == a.only)) files.push_back(f);
    }
  }
  if (files.empty()) {
    std::fprintf(stderr, "error: no cases found under %s\n", a.cases.string().c_str());
    return 2;
  }
  fs::create_directories(a.out);
  std::map<std::string, std::vector<Row>> by_case;
  std::vector<std::string> order;
  int failures = 0;
  for (const auto& file : files) {
    Json document;
    CaseSpec base;
    try {
      document = load_json_file(file.string());
      base = parse_case(document, file.parent_path());
    } catch (const ConfigError& e) {
      std::fprintf(stderr, "error: %s: %s\n", file.string().c_str(), e.what());
      return 2;
    }
    if (base.validation.suite.empty()) continue;
    std::vector<double> resolutions = base.validation.resolutions;
    if (a.quick) resolutions.resize(1);
    order.push_back(base.name);
    for (std::size_t k = 0; k < resolutions.size(); ++k) {
      const double dx = resolutions[k];
      char folder[64];
      std::snprintf(folder, sizeof folder, "dx_%g", dx);
      std::fprintf(stderr, "validate: %s at dx = %g ...\n", base.name.c_str(), dx);
      Row row;
      try {
        row = run_one(file, document, base, dx, a.quick, a.out / base.name / folder);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "error: %s: %s\n", base.name.c_str(), e.what());
        return 1;
      }
      const bool blew_up = row.status != "finished";
      bool ok;
      std::string mismatch;
      if (row.suite == "stress") {
        // A stress case ends as its validation.expect says (judged on the quick run, where it
        // was measured, like a bound); never by losing particles through a wall.
        if (a.quick) mismatch = outcome_mismatch(base.validation.expect, row);
        ok = mismatch.empty() && row.outcome.particles_lost == 0 &&
             (blew_up || std::isfinite(row.outcome.error));
      } else if (!base.validation.known_failure.empty()) {
        // A known failure holds its measured error range: a fix or a worsening turns it red.
        const auto range = base.validation.failure_errors[k];
        ok = !blew_up && row.outcome.error >= range[0] && row.outcome.error <= range[1];
        mismatch = ok ? "" : "known failure left its measured error range";
        std::fprintf(stderr, "  %s: known failure (%s), error range %.4g to %.4g\n",
                     row.name.c_str(), base.validation.known_failure.c_str(), range[0], range[1]);
        row.status = blew_up ? row.status : "known failure";
      } else {
        ok = !blew_up && std::isfinite(row.outcome.error) && row.outcome.error <= row.bound;
      }
      failures += ok ? 0 : 1;
      std::fprintf(stderr, "  %s: error %.4g (bound %.4g), %zu particles, %.1f s, %s%s\n",
                   row.name.c_str(), row.outcome.error, row.bound, row.particles, row.wall,
                   row.status.c_str(), ok ? "" : "  FAILED");
      if (!mismatch.empty())
        std::fprintf(stderr, "    %s: %s\n", row.name.c_str(), mismatch.c_str());
      by_case[base.name].push_back(row);
    }
    // The full run also holds the case to its minimum observed order on the finest pair.
    const auto& rows = by_case[base.name];
    if (!a.quick && base.validation.min_order > 0.0 && rows.size() >= 2) {
      const double observed = convergence_orders(rows).back();
      if (!(observed >= base.validation.min_order)) {
        ++failures;
        std::fprintf(stderr, "  %s: observed order %.3g below min_order %.3g  FAILED\n",
                     base.name.c_str(), observed, base.validation.min_order);
      }
    }
  }

  std::ostringstream csv;
  csv << "suite,case,dx,particles,wall_s,error,bound,status,max_compression,particles_lost,min_dt,"
         "max_kinetic_j,energy_change_j\n";
  std::ostringstream md;
  md << "# sloshsph validation" << (a.quick ? " (quick: coarsest resolutions)" : "") << "\n\n";
  md << "| suite | case | dx (m) | particles | wall (s) | error | observed order | status "
        "|\n|---|---|---|---|---|---|---|---|\n";
  for (const auto& name : order) {
    const auto& rows = by_case[name];
    const auto orders = convergence_orders(rows);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const Row& r = rows[i];
      csv << r.suite << ',' << r.name << ',' << r.dx << ',' << r.particles << ',' << r.wall << ','
          << r.outcome.error << ',' << r.bound << ",\"" << r.status << "\"," << r.max_compression
          << ',' << r.outcome.particles_lost << ',' << r.min_dt << ',' << r.outcome.max_kinetic
          << ',' << r.outcome.energy_change << '\n';
      char order_text[32] = "";
      if (i > 0 && std::isfinite(orders[i - 1]))
        std::snprintf(order_text, sizeof order_text, "%.2f", orders[i - 1]);
      md << "| " << r.suite << " | " << r.name << " | " << r.dx << " | " << r.particles << " | "
         << r.wall << " | " << r.outcome.error << " | " << order_text << " | "
         << (r.status == "finished" || r.status == "known failure" ? r.status : "blow-up")
         << " |\n";
    }
  }
  // One scheme per goal: the validation cases of each metric compared at a common run time.
  std::vector<SchemeResult> runs;
  for (const auto& name : order) {
    for (const Row& r : by_case[name]) {
      if (r.suite == "validation" && r.status == "finished")
        runs.push_back({r.metric, r.name, r.outcome.error, r.wall});
    }
  }
  md << "\nRecommended per goal: the case most accurate for a given run time (the budget is the "
        "median of the cases' longest runs; the smallest error within it wins)"
     << (a.quick ? ". Quick runs have one resolution each, so this compares coarse runs only" : "")
     << ":\n\n| goal (metric) | recommended case | error | wall (s) |\n|---|---|---|---|\n";
  for (const SchemeResult& b : best_per_metric(runs)) {
    md << "| " << b.metric << " | " << b.name << " | " << b.error << " | " << b.wall_seconds
       << " |\n";
  }
  md << "\nMetrics:\n\n";
  for (const auto& name : order) {
    const Row& r = by_case[name].back();
    md << "- **" << name << "**: " << r.outcome.detail << "; largest compression "
       << r.max_compression << ", particles lost " << r.outcome.particles_lost << ", smallest dt "
       << r.min_dt << " s, largest kinetic energy " << r.outcome.max_kinetic
       << " J/m, energy change " << r.outcome.energy_change << " J/m\n";
  }
  write_file_atomically(a.out / "validation.csv", csv.str());
  write_file_atomically(a.out / "validation.md", md.str());
  bool plotted = false;  // the list printed below names only what was written
#ifdef SLOSHSPH_HAVE_VIZ
  try {
    std::vector<viz::Curve> curves;
    for (const auto& name : order) {
      const auto& rows = by_case[name];
      if (rows.empty() || rows.front().suite != "validation") continue;
      if (rows.size() < 2) continue;  // a quick run has one point per case: no curve
      viz::Curve curve{name, {}, {}};
      for (const auto& r : rows) {
        curve.x.push_back(r.wall);
        curve.y.push_back(r.outcome.error);
      }
      curves.push_back(curve);
    }
    if (!curves.empty()) {
      viz::OffscreenContext context(1200, 800);
      viz::plot_error_vs_runtime(context, curves, a.out / "error_vs_runtime.png");
      plotted = true;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "warning: error_vs_runtime.png not drawn: %s\n", e.what());
  }
#endif
  std::printf("validation: %zu cases, %d failed; results in %s (validation.csv, validation.md%s)\n",
              order.size(), failures, a.out.string().c_str(),
              plotted ? ", error_vs_runtime.png" : "");
  return failures == 0 ? 0 : 1;
}

}  // namespace sloshsph::app
