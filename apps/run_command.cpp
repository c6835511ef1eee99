// `sloshsph run`: validate the case, build the run, attach what the case asks for, run it.
#include "arguments.hpp"
#include "build_info.hpp"
#include "case_lookup.hpp"
#include "commands.hpp"
#include "progress.hpp"
#include "rank_session.hpp"
#include "signals.hpp"
#include "sloshsph/case.hpp"
#include "sloshsph/checkpoint.hpp"
#include "sloshsph/guard.hpp"
#include "sloshsph/output_file.hpp"
#include "sloshsph/run.hpp"

#ifdef SLOSHSPH_HAVE_VIZ
#include "sloshsph/viz/output_plan.hpp"
#endif

#include <omp.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>

namespace sloshsph::app {
namespace {

struct RunArguments {
  std::string case_file;
  std::optional<std::filesystem::path> out;
  std::optional<std::filesystem::path> from;  // checkpoint to continue from
  std::vector<std::string> overrides;
  int threads = 0;
  SlabBalance balance = SlabBalance::particle_count;  // on several ranks
};

RunArguments parse_arguments(const std::vector<std::string>& args) {
  RunArguments a;
  for (ArgumentCursor c(args); c.next();) {
    const std::string& arg = c.current();
    if (arg == "--out") {
      a.out = c.value();
    } else if (arg == "--from") {
      a.from = c.value();
    } else if (arg == "--set") {
      a.overrides.push_back(c.value());
    } else if (arg == "--threads") {
      a.threads = std::stoi(c.value());
    } else if (arg == "--balance") {
      const std::string balance = c.value();
      if (balance == "count") {
        a.balance = SlabBalance::particle_count;
      } else if (balance == "cost") {
        a.balance = SlabBalance::measured_cost;
      } else {
        throw ConfigError("--balance", "expects count or cost, not \"" + balance + "\"");
      }
    } else {
      c.take_positional(a.case_file);
    }
  }
  if (a.case_file.empty()) throw ConfigError("run", "expects a case file: sloshsph run CASE.json");
  a.case_file = find_case_file(a.case_file);
  return a;
}

void write_json(const std::filesystem::path& file, const Json& value) {
  write_file_atomically(file, value.dump(2) + '\n');
}

template <class Run>
void print_summary(const Run& run, const Json& summary) {
  std::printf("\nsummary of %s\n", run.spec().name.c_str());
  std::printf("  fluid particles          %zu (walls %zu)\n", run.global_state().fluid.size(),
              run.global_state().walls.size());
  std::printf("  steps                    %llu, smallest dt %.3e s\n",
              static_cast<unsigned long long>(run.global_state().step), run.global_state().min_dt);
  std::printf("  wall time                %.2f s\n", summary["wall_seconds"].get<double>());
  std::printf("  particle-steps per s     %.3e\n",
              summary["particle_steps_per_second"].get<double>());
  std::printf("  largest |rho/rho0 - 1|   %.4f %%%s\n", 100.0 * run.global_state().max_compression,
              run.global_state().max_compression > 0.01
                  ? "  (over 1 %: impacts reach v / c0; raise c0 for less)"
                  : "");
  // Against the highest phase c0: speeds peak in the most violent phase.
  const double mach = run.global_state().max_speed / summary["c0"].get<double>();
  std::printf(
      "  largest speed            %.3f m/s = %.3f c0%s\n", run.global_state().max_speed, mach,
      mach > 0.1 ? "  (over 0.1 c0: raise the phase's sound_speed.expected_max_speed)" : "");
  for (const auto& phase : summary["phases"]) {
    if (!phase.contains("wall_seconds")) continue;  // continued from an older checkpoint
    std::string changes;
    for (const auto& change : phase.value("c0_changes", Json::array())) {
      char text[64];
      std::snprintf(text, sizeof text, ", %.0f m/s from %.3g s", change["c0"].get<double>(),
                    change["at"].get<double>());
      changes += text;
    }
    std::printf(
        "  phase %-18s %.3f s simulated at c0 %.0f m/s%s: %lld steps, %.1f s wall = %.1f s "
        "per simulated second\n",
        phase["name"].get<std::string>().c_str(), phase["simulated_seconds"].get<double>(),
        phase["c0"].get<double>(), changes.c_str(), phase["steps"].get<long long>(),
        phase["wall_seconds"].get<double>(),
        phase["wall_seconds_per_simulated_second"].get<double>());
    if (phase.contains("extremes")) {
      const Json& e = phase["extremes"];
      std::printf(
          "  %-24s largest speed %.2f m/s = %.3f c0 at %.3f s, compression %.3f %% at "
          "%.3f s\n",
          "", e["max_speed"].get<double>(), e["max_speed_over_c0"].get<double>(),
          e["max_speed_time"].get<double>(), 100.0 * e["max_compression"].get<double>(),
          e["max_compression_time"].get<double>());
    }
  }
  for (const auto& report : run.phase_reports()) {
    if (report.fill_fractions.size() < 2) continue;
    std::printf("  fill fractions at end of %s:", report.name.c_str());
    for (std::size_t c = 0; c < report.fill_fractions.size(); ++c) {
      std::printf(" %s %.3f", compartment_names(run.spec())[c].c_str(), report.fill_fractions[c]);
    }
    std::printf("\n");
  }
  if (summary.contains("peak_skin_pressure") && summary.contains("pressure_samples") &&
      summary["pressure_samples"].get<std::size_t>() > 0) {
    std::printf("  peak |pressure| per skin (Pa at s):\n");
    for (const auto& [name, peak] : summary["peak_skin_pressure"].items()) {
      std::printf("    %-6s %11.1f at %.3f\n", name.c_str(),
                  peak["peak_pressure_pa"].template get<double>(),
                  peak["time_s"].template get<double>());
    }
  }
  if (summary.contains("analytic_check")) {
    const Json& check = summary["analytic_check"];
    std::printf("  full-compartment check %s: relative L2 error %.4f\n",
                check["compartment"].get<std::string>().c_str(),
                check["relative_l2_error"].get<double>());
    if (check.contains("compartment_full") && !check["compartment_full"].get<bool>()) {
      std::fprintf(stderr,
                   "warning: compartment %s was not full (fill %.3f at the least, %.3f when full "
                   "at this dx): m_c a_n / w holds only for a full compartment, so its error "
                   "means nothing\n",
                   check["compartment"].get<std::string>().c_str(),
                   check["compartment_fill"].get<double>(),
                   check["lattice_full_fill"].get<double>());
    }
  }
  if (summary.contains("hydrostatic_profile_max_relative_deviation")) {
    std::printf("  hydrostatic profile: largest deviation %.4f\n",
                summary["hydrostatic_profile_max_relative_deviation"].get<double>());
  }
}

// A word as a POSIX shell reads it back: as it is when plain, else in single quotes.
std::string shell_word(const std::string& word) {
  const bool plain = !word.empty() && word.find_first_not_of(
                                          "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                          "0123456789_./=:,+-@%") == std::string::npos;
  if (plain) return word;
  std::string quoted = "'";
  for (const char c : word) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

// The command line that continues an interrupted run from its checkpoint, ready to paste.
// A run on several ranks is continued on as many (any count would do: the checkpoint is the
// one-process file).
std::string continue_command(const RunArguments& a, const std::filesystem::path& out,
                             const std::filesystem::path& checkpoint, int ranks) {
  std::string line = ranks > 1 ? "mpiexec -n " + std::to_string(ranks) + " " : std::string();
  line += "sloshsph run " + shell_word(a.case_file) + " --out " + shell_word(out);
  for (const auto& o : a.overrides) line += " --set " + shell_word(o);
  if (a.threads > 0) line += " --threads " + std::to_string(a.threads);
  if (ranks > 1 && a.balance == SlabBalance::measured_cost) line += " --balance cost";
  return line + " --from " + shell_word(checkpoint);
}

// Exit status of a run stopped because an output could not be written (disk full, I/O error).
constexpr int output_error_status = 4;

template <class Run>
void report_output_error(const OutputError& e, const Run& run, const RunArguments& a,
                         const std::filesystem::path& out, int ranks) {
  const CheckpointRecord& good = run.last_checkpoint_record();
  if (good.file.empty()) {
    std::fprintf(stderr, "error: %s; stopped at step %llu, no checkpoint written yet\n", e.what(),
                 static_cast<unsigned long long>(run.state().step));
    return;
  }
  std::fprintf(stderr,
               "error: %s; stopped at step %llu; last good checkpoint %s; once there is room, "
               "continue with:\n  %s\n",
               e.what(), static_cast<unsigned long long>(run.state().step), describe(good).c_str(),
               continue_command(a, out, good.file, ranks).c_str());
}

// What run_command reads before it knows the case's dimension.
struct RunInputs {
  RunArguments arguments;
  CaseSpec spec;
#ifdef SLOSHSPH_HAVE_VIZ
  viz::OutputPlan viz_plan;
#endif
};

template <int Dim>
int run_case(RunInputs& inputs, const std::atomic<bool>& stop_flag, const RankSession& session);

}  // namespace

int run_command(const std::vector<std::string>& args) {
  // MPI (under mpirun) first, so that the stop handlers below are the ones that stay.
  const RankSession session;
  // From the start: a signal during set-up or restore stops at once (nothing to save yet).
  const std::atomic<bool>& stop_flag = install_stop_signal_handlers();
  RunInputs inputs;
  RunArguments& arguments = inputs.arguments;
  CaseSpec& spec = inputs.spec;
#ifdef SLOSHSPH_HAVE_VIZ
  viz::OutputPlan& viz_plan = inputs.viz_plan;
#endif
  try {
    arguments = parse_arguments(args);
    Json document = load_json_file(arguments.case_file);
    for (const auto& o : arguments.overrides) apply_override(document, o);
    OutputSectionHook hook;
#ifdef SLOSHSPH_HAVE_VIZ
    hook = [&](ConfigNode& output) { viz_plan = viz::OutputPlan::parse(output); };
#endif
    spec = parse_case(document, std::filesystem::path(arguments.case_file).parent_path(), hook);
    // Before anything is placed: a case that cannot fit is refused at once.
    check_resources(spec, available_memory_bytes());
  } catch (const std::exception& e) {  // every rank sees the same: rank 0 says it
    if (session.root()) std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  if (arguments.threads > 0) omp_set_num_threads(arguments.threads);
  return spec.dimension == 3 ? run_case<3>(inputs, stop_flag, session)
                             : run_case<2>(inputs, stop_flag, session);
}

namespace {

template <int Dim>
int run_case(RunInputs& inputs, const std::atomic<bool>& stop_flag, const RankSession& session) {
  const bool root = session.root();
  const RunArguments& arguments = inputs.arguments;
  CaseSpec& spec = inputs.spec;
#ifdef SLOSHSPH_HAVE_VIZ
  viz::OutputPlan& viz_plan = inputs.viz_plan;
#endif
  try {
    const std::filesystem::path out =
        arguments.out ? *arguments.out : std::filesystem::path("runs") / spec.name;
    BasicTankRun<Dim> run(spec);
    if (session.size() > 1) {
      try {
        run.decompose(session.communicator(), arguments.balance);
      } catch (const std::invalid_argument& e) {  // the same on every rank
        if (root) std::fprintf(stderr, "error: %s on %d ranks\n", e.what(), session.size());
        return 2;
      }
    }
    spec.resolved["derived"]["ranks"] = session.size();
    spec.resolved["derived"]["fluid_particles"] = run.fill_particles();
    spec.resolved["derived"]["wall_particles"] = run.state().walls.size();
    spec.resolved["derived"]["threads"] = omp_get_max_threads();
    spec.resolved["build"] = build_info();  // after the run's copy: checkpoints do not hold it
    if (run.fill_particles() == 0) {
      if (root) std::fprintf(stderr, "error: /fill: the fill places no fluid particles\n");
      return 2;
    }
    // Rank 0 writes every output; the other ranks only step their share.
    if (root) {
      std::filesystem::create_directories(out);
      write_json(out / "resolved.json", spec.resolved);
    }
    std::string sound_speeds;
    for (const auto& phase : spec.phases) {
      char text[64];
      std::snprintf(text, sizeof text, "%s%s %.3g", sound_speeds.empty() ? "" : ", ",
                    phase.name.c_str(), phase.sound_speed);
      sound_speeds += text;
      for (const auto& change : phase.sound_speed_changes) {
        if (change.at >= phase.duration) continue;
        std::snprintf(text, sizeof text, " (%.3g from %.3g s)", change.sound_speed, change.at);
        sound_speeds += text;
      }
    }
    std::string ranks;
    if (session.size() > 1) ranks = std::to_string(session.size()) + " ranks x ";
    if (root) {
      std::fprintf(stderr,
                   "sloshsph: %s: %zu fluid and %zu wall particles, dx = %g m, c0 = %s m/s, %s%d "
                   "threads -> %s\n",
                   spec.name.c_str(), run.fill_particles(), run.state().walls.size(), spec.model.dx,
                   sound_speeds.c_str(), ranks.c_str(), omp_get_max_threads(),
                   out.string().c_str());
      attach_case_analyzers(run, out);
    }
#ifdef SLOSHSPH_HAVE_VIZ
    // On several ranks every rank writes its own VTU pieces (rank 0 the rest as well).
    const Communicator* share_ranks = session.size() > 1 ? &session.communicator() : nullptr;
    if (!root && viz_plan.vtu) std::filesystem::create_directories(out);
    for (auto& observer : viz_plan.make_observers(out, share_ranks))
      run.add_observer(std::move(observer));
#endif
    if (arguments.from) {
      try {
        run.restore(read_checkpoint<Dim>(*arguments.from));
      } catch (const CheckpointError& e) {  // every rank reads the same file
        if (root) {
          std::fprintf(stderr, "error: --from %s: %s\n", arguments.from->string().c_str(),
                       e.what());
        }
        return 2;
      }
      if (root)
        std::fprintf(
            stderr, "sloshsph: continuing from %s: step %llu, phase %s, t = %.6g s\n",
            arguments.from->string().c_str(), static_cast<unsigned long long>(run.state().step),
            run.current_phase() < spec.phases.size() ? spec.phases[run.current_phase()].name.c_str()
                                                     : "end",
            run.state().time);
    }
    if (spec.output.checkpoints) {
      run.set_checkpoint_plan({out, spec.output.checkpoint_every, [](const std::string& message) {
                                 std::fprintf(stderr, "\nwarning: %s\n", message.c_str());
                               }});
    }
    run.set_stop_flag(&stop_flag);
    ProgressPrinter printer(spec.output.log_interval);
    int status = 0;
    bool finished = false;
    try {
      set_graceful_stop(true);  // while it steps, a first signal stops it with a checkpoint
      ProgressCallback progress;
      if (root) progress = [&](const ProgressInfo& info) { printer(info); };
      finished = run.run(progress);
      set_graceful_stop(false);
    } catch (const BlowUp& e) {  // every rank's guard stops at the same step
      set_graceful_stop(false);
      printer.finish();
      if (root) std::fprintf(stderr, "error: %s\n", e.what());
      status = 3;
    } catch (const OutputError& e) {
      set_graceful_stop(false);
      // The histories up to the failed row are intact; a continue from the last good checkpoint
      // cuts them back to its length and writes the rest.
      printer.finish();
      report_output_error(e, run, arguments, out, session.size());
      return session.stop_all(output_error_status);
    }
    printer.finish();
    const int signal = received_stop_signal();
    const bool interrupted = status == 0 && !finished && signal != 0;
    if (interrupted) status = exit_status_for_signal(signal);
    Json decomposition = Json::array();
    if (run.decomposition()) {
      for (const auto& load : run.decomposition()->loads()) {
        decomposition.push_back({{"owned", load.owned},
                                 {"halo", load.halo},
                                 {"migrated", load.migrated},
                                 {"halo_update_bytes", load.halo_update_bytes},
                                 {"sent_bytes", load.sent_bytes},
                                 {"waiting_seconds", load.waiting_seconds},
                                 {"share", load.share}});
      }
    }
    if (!root) return status;
    Json summary = run.summary();
    summary["ranks"] = session.size();
    if (session.size() > 1) {
      summary["balance"] = arguments.balance == SlabBalance::measured_cost ? "cost" : "count";
    }
    // Per rank at the end: particles owned and held as halo copies, particles sent to other
    // slabs over the run, the bytes one halo update after the drift sends, all it sent, and its
    // time in the communicator's calls (waits for the other ranks included).
    if (!decomposition.empty()) summary["decomposition"] = decomposition;
    summary["status"] = interrupted ? "interrupted" : status == 0 ? "finished" : "blow-up";
    summary["build"] = build_info();
    try {
      write_json(out / "summary.json", summary);
    } catch (const OutputError& e) {
      report_output_error(e, run, arguments, out, session.size());
      return session.stop_all(output_error_status);
    }
    print_summary(run, summary);
#ifdef SLOSHSPH_HAVE_VIZ
    // Also after a blow-up: the frames and histories up to it are what explains it.
    for (const auto& line : viz_plan.finish_run(out)) std::printf("  %s\n", line.c_str());
#endif
    std::printf("  outputs in %s\n", out.string().c_str());
    if (interrupted) {
      const auto& checkpoint = run.last_checkpoint();
      if (checkpoint.empty()) {
        std::fprintf(
            stderr,
            "sloshsph: interrupted by signal %d; checkpoints are off (output.checkpoint.enabled)\n",
            signal);
      } else {
        std::fprintf(stderr,
                     "sloshsph: interrupted by signal %d at step %llu; checkpoint written to %s\n"
                     "continue with:\n  %s\n",
                     signal, static_cast<unsigned long long>(run.state().step),
                     checkpoint.string().c_str(),
                     continue_command(arguments, out, checkpoint, session.size()).c_str());
      }
    }
    return status;
  } catch (const OutputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return session.stop_all(output_error_status);
  } catch (const std::exception& e) {
    if (session.size() > 1) {
      std::fprintf(stderr, "error: rank %d of %d: %s\n", session.rank(), session.size(), e.what());
    } else {
      std::fprintf(stderr, "error: %s\n", e.what());
    }
    return session.stop_all(1);
  }
}

}  // namespace

}  // namespace sloshsph::app
