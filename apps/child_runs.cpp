#include "child_runs.hpp"

#include <fcntl.h>
#include <omp.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <map>
#include <thread>

#include "case_lookup.hpp"
#include "signals.hpp"

#ifdef SLOSHSPH_HAVE_VIZ
#include "sloshsph/viz/output_plan.hpp"
#endif

namespace sloshsph::app {
namespace {

namespace fs = std::filesystem;

std::optional<Json> read_summary(const fs::path& directory) {
  std::ifstream in(directory / "summary.json");
  if (!in) return std::nullopt;
  try {
    return Json::parse(in);
  } catch (const Json::exception&) {
    return std::nullopt;  // a summary cut short by a crash: run it again
  }
}

bool finished(const std::optional<Json>& summary) {
  return summary && summary->value("status", std::string()) == "finished";
}

std::string self_executable() {
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  return error ? std::string("sloshsph") : self.string();
}

// Starts `sloshsph run` for one run (from the checkpoint `from` unless empty) with its output
// going to the run's run.log.
pid_t start_child(const BatchOptions& o, const ChildRun& run, int threads, const fs::path& from) {
  fs::create_directories(run.directory);
  std::vector<std::string> args = {"sloshsph", "run", o.case_file, "--out", run.directory.string()};
  for (const auto& s : o.overrides) args.insert(args.end(), {"--set", s});
  for (const auto& s : run.overrides) args.insert(args.end(), {"--set", s});
  args.insert(args.end(), {"--threads", std::to_string(threads)});
  if (!from.empty()) args.insert(args.end(), {"--from", from.string()});
  const std::string executable = self_executable();
  const std::string log = (run.directory / "run.log").string();

  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("cannot start a process for " + run.title);
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      ::close(fd);
    }
    execv(executable.c_str(), argv.data());
    std::perror("sloshsph: exec");
    _exit(127);
  }
  return pid;
}

}  // namespace

int parse_count(const std::string& text, const std::string& option, int low) {
  int value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size() || value < low) {
    throw ConfigError(option, "expects a whole number of at least " + std::to_string(low) +
                                  ", got \"" + text + "\"");
  }
  return value;
}

void take_batch_argument(ArgumentCursor& c, BatchOptions& o) {
  const std::string& arg = c.current();
  if (arg == "--out") {
    o.out = c.value();
  } else if (arg == "--set") {
    o.overrides.push_back(c.value());
  } else if (arg == "--jobs") {
    o.jobs = parse_count(c.value(), arg, 1);
  } else if (arg == "--threads") {
    o.threads = parse_count(c.value(), arg, 1);
  } else {
    c.take_positional(o.case_file);
    o.case_file = find_case_file(o.case_file);
  }
}

Json case_document(const BatchOptions& o) {
  Json document = load_json_file(o.case_file);
  for (const auto& s : o.overrides) apply_override(document, s);
  return document;
}

CaseSpec check_case(const BatchOptions& o, const std::vector<std::string>& more) {
  Json document = case_document(o);
  for (const auto& s : more) apply_override(document, s);
  OutputSectionHook hook;
#ifdef SLOSHSPH_HAVE_VIZ
  hook = [](ConfigNode& output) { viz::OutputPlan::parse(output); };
#endif
  return parse_case(document, fs::path(o.case_file).parent_path(), hook);
}

void run_children(const BatchOptions& o, const fs::path& out, const std::string& what,
                  std::vector<ChildRun>& runs) {
  fs::create_directories(out);
  const int jobs = std::max(1, std::min<int>(o.jobs, static_cast<int>(runs.size())));
  const int threads = o.threads > 0 ? o.threads : std::max(1, omp_get_num_procs() / jobs);
  std::printf("%s -> %s (%d at a time, %d threads each)\n", what.c_str(), out.string().c_str(),
              jobs, threads);
  const std::atomic<bool>& stop = install_stop_signal_handlers();
  set_graceful_stop(true);  // the first signal is forwarded to the runs, which checkpoint

  std::vector<std::size_t> order(runs.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&runs](std::size_t a, std::size_t b) {
    return runs[a].expected_cost > runs[b].expected_cost;
  });
  std::map<pid_t, std::size_t> running;
  std::vector<std::size_t> waiting = order;  // not yet started, dearest first
  bool forwarded = false;
  // Where a run starts: its own checkpoint (an interrupted run continues), the settled state
  // of the run it settles with, or afresh; nothing yet while that run is still settling.
  enum class Start { wait, afresh, own_checkpoint, shared_settle };
  auto start_of = [&runs](const ChildRun& run) {
    if (fs::exists(run.directory / "checkpoint.h5")) return Start::own_checkpoint;
    if (!run.settles_with) return Start::afresh;
    const ChildRun& settler = runs[*run.settles_with];
    if (fs::exists(settler.directory / "settled.h5")) return Start::shared_settle;
    return settler.state == "pending" || settler.state == "running" ? Start::wait : Start::afresh;
  };
  auto launch_more = [&]() {
    for (auto it = waiting.begin();
         !stop.load() && static_cast<int>(running.size()) < jobs && it != waiting.end();) {
      ChildRun& run = runs[*it];
      run.summary = read_summary(run.directory);
      if (finished(run.summary)) {
        run.state = "skipped";
        std::printf("  %s: already finished, skipped\n", run.title.c_str());
        it = waiting.erase(it);
        continue;
      }
      const Start start = start_of(run);
      if (start == Start::wait) {
        ++it;
        continue;
      }
      fs::path from;
      std::string how = "started";
      if (start == Start::own_checkpoint) {
        from = run.directory / "checkpoint.h5";
        how = "continuing from checkpoint.h5";
      } else if (start == Start::shared_settle) {
        const ChildRun& settler = runs[*run.settles_with];
        from = settler.directory / "settled.h5";
        how = "started from the settled state of " + settler.title;
      }
      running[start_child(o, run, threads, from)] = *it;
      run.state = "running";
      std::printf("  %s: %s (log in %s)\n", run.title.c_str(), how.c_str(),
                  (run.directory / "run.log").string().c_str());
      std::fflush(stdout);
      it = waiting.erase(it);
    }
  };
  launch_more();
  while (!running.empty()) {
    if (stop.load() && !forwarded) {
      // Each run checkpoints and exits on the signal; a terminal's Ctrl-C reaches them anyway.
      for (const auto& [pid, index] : running) kill(pid, received_stop_signal());
      forwarded = true;
    }
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid <= 0) {
      launch_more();  // a run waiting for another's settled state may start now
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      continue;
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    ChildRun& run = runs[it->second];
    running.erase(it);
    run.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    run.summary = read_summary(run.directory);
    run.state = run.exit_status == 0 && finished(run.summary)      ? "finished"
                : run.exit_status == 130 || run.exit_status == 143 ? "interrupted"
                                                                   : "failed";
    std::printf("  %s: %s (exit %d)\n", run.title.c_str(), run.state.c_str(), run.exit_status);
    std::fflush(stdout);
    launch_more();
  }
}

int batch_exit_status(const std::string& command, const std::vector<ChildRun>& runs) {
  if (const int signal = received_stop_signal(); signal != 0) {
    std::fprintf(stderr, "%s interrupted; run the same command again to resume it\n",
                 command.c_str());
    return exit_status_for_signal(signal);
  }
  int failed = 0;
  for (const auto& run : runs) {
    if (run.state == "failed") {
      std::fprintf(stderr, "error: %s failed (exit %d), see %s\n", run.title.c_str(),
                   run.exit_status, (run.directory / "run.log").string().c_str());
      ++failed;
    }
  }
  return failed ? 1 : 0;
}

}  // namespace sloshsph::app
