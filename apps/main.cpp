// sloshsph command line: thin dispatch to the subcommands.
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "build_info.hpp"
#include "commands.hpp"
#include "signals.hpp"

namespace {

struct Command {
  const char* name;
  int (*handler)(const std::vector<std::string>&);
  const char* usage;
};

const Command kCommands[] = {
    {"run", sloshsph::app::run_command,
     R"(  sloshsph run CASE [--out DIR] [--set path.to.key=value ...] [--threads N] [--from FILE.h5]
                    [--balance count|cost]
      Run a case: a file, or the name of a shipped case (sloshsph run wingtank_80). Outputs
      (resolved.json, summary.json, CSV histories and whatever the case's "output" section
      asks for) go to DIR (default: runs/<case name>).
      --set overrides any case key, e.g. --set resolution.dx=0.01 --set phases.1.duration=2
      --from FILE.h5 continues from a checkpoint (checkpoint.h5, or settled.h5 to shake a
      settled fill with other gust parameters); see solver/CHECKPOINT.md
      Under mpiexec -n N (or scripts/run-ranks N CASE) the fluid is split over N ranks, with
      the same results bit for bit; see the README, "Running on several ranks"
      --balance count|cost: on several ranks, slabs of equal particle counts (the default)
      or of counts in proportion to each rank's measured speed
)"},
    {"sweep", sloshsph::app::sweep_command,
     R"(  sloshsph sweep CASE --fill 0.2:0.9:0.1|0.3,0.5 [--out DIR] [--jobs N] [--threads N] [--set ...]
      Run the case once per fill level (DIR/fill_0.30/ ...), N at a time; sweep.csv and
      sweep.md give the peak skin pressures and the worst case. Rerun to resume.
)"},
    {"converge", sloshsph::app::converge_command,
     R"(  sloshsph converge CASE --dx 0.04,0.03,0.02 [--c0 80,160] [--out DIR] [--jobs N]
                    [--threads N] [--set ...]
      Run the case at each dx (and each c0: the sound speed of every phase that records,
      replacing its c0 changes; a settle keeps the case's, and is run once per dx: the other
      c0 start from the largest's settled.h5), DIR/dx_0.03_c0_80/ ..., N at a
      time. converge.csv, converge.md and converge.png give each skin's peak |pressure|, its
      difference to the finest setting, the observed order over three dx, and the wall times.
      Rerun to resume.
)"},
    {"bench", sloshsph::app::bench_command,
     R"(  sloshsph bench [CASE] [--set key=value ...] [--steps N] [--settle N] [--threads 1,2]
                 [--from CHECKPOINT]
      Time N steps (default 100, after 200 settling steps, or from the checkpoint's state) of
      a case (default wingtank_80) with no output, on each thread count; print rates,
      neighbour-list rebuilds and peak memory.
)"},
    {"validate", sloshsph::app::validate_command,
     R"(  sloshsph validate [--quick] [--suite all|validation|stress] [--only NAME] [--skip A,B]
                    [--cases DIR] [--out DIR] [--threads N]
      Run the validation cases (each at its resolutions: error against the analytic reference
      and wall time) and the stress cases (stability), from DIR/validation and DIR/stress
      (default: the shipped cases). Writes validation.csv, validation.md and
      error_vs_runtime.png to DIR (default runs/validate). Every error must be under its case's
      bound, and a full run must reach its min_order (exit 1 if not). --quick: coarsest
      resolution only, stress cases shortened.
)"},
};

const char* kExitCodes = R"(
exit codes: 0 done, 1 runtime error, 2 invalid case, arguments or checkpoint, 3 blow-up (run
  stopped), 4 an output could not be written (disk full, file-size limit, I/O error: the
  message names the file and the checkpoint to continue from), 129/130/143 stopped by
  SIGHUP/SIGINT/SIGTERM (while stepping: after writing a checkpoint; a second signal, or one
  during set-up, stops at once)
)";

void print_usage(std::FILE* out) {
  std::fputs("sloshsph - SPH fuel sloshing in wing tanks\n\nusage:\n", out);
  for (const Command& c : kCommands) std::fputs(c.usage, out);
  std::fputs("  sloshsph COMMAND --help     that command's usage\n", out);
  std::fputs("  sloshsph --version          version, commit and build options\n", out);
  std::fputs(kExitCodes, out);
}

bool asks_for_help(const std::vector<std::string>& args) {
  for (const auto& arg : args) {
    if (arg == "--help" || arg == "-h") return true;
  }
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  sloshsph::app::install_stop_signal_handlers();
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    print_usage(args.empty() ? stderr : stdout);
    return args.empty() ? 2 : 0;
  }
  if (args[0] == "--version" || args[0] == "version") {
    std::fputs(sloshsph::app::version_text().c_str(), stdout);
    return 0;
  }
  const std::string command = args[0];
  args.erase(args.begin());
  for (const Command& c : kCommands) {
    if (command != c.name) continue;
    if (asks_for_help(args)) {
      std::printf("usage:\n%s%s", c.usage, kExitCodes);
      return 0;
    }
    return c.handler(args);
  }
  std::fprintf(stderr, "error: unknown command \"%s\" (see sloshsph --help)\n", command.c_str());
  return 2;
}
