// `sloshsph bench`: times a fixed number of steps of a case at full resolution, with no output,
// on 1 and 2 threads (or the counts given), and reports rates and peak memory.
#include <omp.h>
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <optional>
#include <sstream>

#include "arguments.hpp"
#include "build_info.hpp"
#include "case_lookup.hpp"
#include "commands.hpp"
#include "sloshsph/case.hpp"
#include "sloshsph/checkpoint.hpp"
#include "sloshsph/run.hpp"

namespace sloshsph::app {
namespace {

struct BenchArguments {
  std::string case_file = "wingtank_80";
  std::vector<std::string> overrides;
  std::uint64_t settle_steps = 200;
  std::uint64_t steps = 100;
  std::vector<int> threads{1, 2};
  std::optional<std::filesystem::path> from;  // a checkpoint to time from (no settling)
};

std::vector<int> parse_thread_list(const std::string& text) {
  std::vector<int> counts;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, ',')) {
    const int n = std::stoi(item);
    if (n < 1) throw ConfigError("--threads", "thread counts must be positive");
    counts.push_back(n);
  }
  if (counts.empty()) throw ConfigError("--threads", "expects a list such as 1,2");
  return counts;
}

BenchArguments parse_arguments(const std::vector<std::string>& args) {
  BenchArguments a;
  std::string case_file;
  for (ArgumentCursor c(args); c.next();) {
    const std::string& arg = c.current();
    if (arg == "--set") {
      a.overrides.push_back(c.value());
    } else if (arg == "--steps") {
      a.steps = std::stoull(c.value());
    } else if (arg == "--settle") {
      a.settle_steps = std::stoull(c.value());
    } else if (arg == "--threads") {
      a.threads = parse_thread_list(c.value());
    } else if (arg == "--from") {
      a.from = c.value();
    } else {
      c.take_positional(case_file);
    }
  }
  if (!case_file.empty()) a.case_file = case_file;
  a.case_file = find_case_file(a.case_file);
  if (a.steps == 0) throw ConfigError("--steps", "must be at least 1");
  return a;
}

double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double peak_resident_bytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) * 1024.0;  // ru_maxrss is in KiB on Linux
}

template <int Dim>
int bench_case(const BenchArguments& arguments, const CaseSpec& spec);

}  // namespace

int bench_command(const std::vector<std::string>& args) {
  BenchArguments arguments;
  CaseSpec spec;
  try {
    arguments = parse_arguments(args);
    Json document = load_json_file(arguments.case_file);
    for (const auto& o : arguments.overrides) apply_override(document, o);
    // The benchmark writes nothing: a case's frames, VTU and plots are passed over.
    spec = parse_case(document, std::filesystem::path(arguments.case_file).parent_path(),
                      pass_over_in_situ_output());
    check_resources(spec, available_memory_bytes());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  return spec.dimension == 3 ? bench_case<3>(arguments, spec) : bench_case<2>(arguments, spec);
}

namespace {

template <int Dim>
int bench_case(const BenchArguments& arguments, const CaseSpec& spec) {
  try {
    using Clock = std::chrono::steady_clock;
    // No analyzers or observers: the run only steps. The settling steps (the case's first,
    // damped phase) take the fill off its lattice so that the timed steps see a real state.
    BasicTankRun<Dim> run(spec);
    const std::size_t fluid = run.state().fluid.size();
    std::printf("bench %s: %zu fluid + %zu wall particles, dx = %g m, h = %g m\n",
                spec.name.c_str(), fluid, run.state().walls.size(), spec.model.dx, spec.model.h);
    if (arguments.from) {
      // The state where a run spends its time (mid-gust, say) instead of the settle's start.
      try {
        run.restore(read_checkpoint<Dim>(*arguments.from));
      } catch (const std::exception& e) {
        std::fprintf(stderr, "error: --from %s: %s\n", arguments.from->string().c_str(), e.what());
        return 2;
      }
      if (run.current_phase() >= spec.phases.size()) {
        std::fprintf(stderr,
                     "error: --from %s: the run had finished every phase; there is nothing to "
                     "time (take a checkpoint written before the end)\n",
                     arguments.from->string().c_str());
        return 2;
      }
      std::printf("from %s: phase %s, t = %.6g s\n", arguments.from->string().c_str(),
                  spec.phases[run.current_phase()].name.c_str(), run.state().time);
    } else {
      const auto settle_start = Clock::now();
      if (arguments.settle_steps > 0) run.run({}, arguments.settle_steps);  // 0: no limit
      std::printf("settled %llu steps in %.2f s (threads %d)\n",
                  static_cast<unsigned long long>(arguments.settle_steps),
                  std::chrono::duration<double>(Clock::now() - settle_start).count(),
                  omp_get_max_threads());
    }

    std::printf("%8s %7s %10s %22s %19s %20s\n", "threads", "steps", "wall_s",
                "particle_steps_per_s", "pairs_per_particle", "pair_evals_per_s");
    double first_rate = 0.0;
    for (const int threads : arguments.threads) {
      omp_set_num_threads(threads);
      const auto start = Clock::now();
      const double cpu_start = process_cpu_seconds();
      const std::uint64_t builds_before = run.integrator().rates().neighbours().build_count();
      run.run({}, arguments.steps);
      const std::uint64_t builds =
          run.integrator().rates().neighbours().build_count() - builds_before;
      const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
      const double cpu_seconds = process_cpu_seconds() - cpu_start;
      const double steps = static_cast<double>(arguments.steps);
      const double rate = steps * static_cast<double>(fluid) / seconds;
      // Fluid-fluid pairs within the support, each counted from both sides, per step.
      const double pairs = static_cast<double>(run.integrator().rates().last_pair_count());
      std::printf("%8d %7llu %10.3f %22.4e %19.2f %20.4e\n", threads,
                  static_cast<unsigned long long>(arguments.steps), seconds, rate,
                  pairs / static_cast<double>(fluid), pairs * steps / seconds);
      std::printf(
          "%8s neighbour candidates found %llu times in %llu steps, %.2f per particle, skin "
          "%.3g h\n",
          "", static_cast<unsigned long long>(builds),
          static_cast<unsigned long long>(arguments.steps),
          static_cast<double>(run.integrator().rates().neighbours().candidate_count()) /
              static_cast<double>(fluid),
          run.integrator().neighbour_skin_over_h());
      // CPU time of all threads: with other work on the machine, steps x particles / CPU time
      // per thread tracks the code's cost better than the wall-clock rate.
      std::printf("%8s cpu %.3f s: %.4e particle-steps per CPU second\n", "", cpu_seconds,
                  steps * static_cast<double>(fluid) / cpu_seconds);
      if (first_rate == 0.0) {
        first_rate = rate;
      } else {
        std::printf("%8s speed-up over %d thread(s): %.3f\n", "", arguments.threads.front(),
                    rate / first_rate);
      }
    }
    const double peak = peak_resident_bytes();
    std::printf("peak resident memory %.1f MiB = %.0f bytes per fluid particle\n",
                peak / (1024.0 * 1024.0), peak / static_cast<double>(fluid));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}

}  // namespace

}  // namespace sloshsph::app
