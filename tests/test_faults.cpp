// Fault injection on the sloshsph binary: kill -9 at many moments, each followed by a continue
// from the newest checkpoint, and a file-size limit hit mid-run. Neither may lose or repeat a
// row of any history, nor change the final state by a bit.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <csignal>
#include <random>

#include "app_test_support.hpp"
#include "sloshsph/checkpoint.hpp"

namespace {

using namespace sloshsph::app_testing;

const std::string kWingTank = std::string(SLOSHSPH_SOURCE_DIR) + "/cases/wingtank_30.json";
const std::vector<std::string> kHistories = {"pressures.csv", "cog.csv", "compartments.csv",
                                             "extremes.csv", "analytic_check.csv"};

// A coarse tank (a few hundred particles, about a second a run) with histories sampled every
// `every` seconds and a checkpoint every 10 ms: kills land in set-up, steps, row writes and
// checkpoint writes.
std::vector<std::string> tiny_run(const fs::path& out, double every = 0.005) {
  Json output = {{"pressures", {{"every", every}}}, {"cog", {{"every", every}}},
                 {"extremes", {{"every", every}}},  {"analytic_check", {{"compartment", "C01"}}},
                 {"checkpoint", {{"every", 0.01}}}, {"log_interval", 1.0}};
  return {"run",       kWingTank,
          "--threads", "1",
          "--set",     "resolution.dx=0.04",
          "--set",     "phases.0.duration=0.05",
          "--set",     "phases.1.duration=0.25",
          "--set",     "output=" + output.dump(),
          "--out",     out.string()};
}

// What must come out the same: every history, and the final state bit for bit.
std::string differences(const fs::path& expected, const fs::path& actual) {
  std::string out;
  for (const auto& csv : kHistories) {
    if (file_text(expected / csv) != file_text(actual / csv)) out += csv + " differs; ";
  }
  const sloshsph::RunSnapshot a = sloshsph::read_checkpoint(expected / "final.h5");
  const sloshsph::RunSnapshot b = sloshsph::read_checkpoint(actual / "final.h5");
  if (a.state.step != b.state.step || a.state.time != b.state.time) out += "step or time; ";
  if (a.state.fluid.position != b.state.fluid.position ||
      a.state.fluid.velocity != b.state.fluid.velocity ||
      a.state.fluid.density != b.state.fluid.density || a.state.fluid.id != b.state.fluid.id)
    out += "final particle state; ";
  if (a.analyzers != b.analyzers) out += "analyzer state; ";
  return out;
}

TEST(FaultInjection, KillNineAtFiftyMomentsThenContinuingLosesAndRepeatsNoRow) {
  const fs::path straight = scratch_dir("faults_straight");
  const auto started = std::chrono::steady_clock::now();
  const Result reference = run_binary(tiny_run(straight), straight / "log");
  ASSERT_EQ(reference.status, 0) << reference.output;
  const double run_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();

  // Moments uniform over the first 40 % of a whole run: set-up and restore included, and each
  // continue gets a little further. A fixed seed names every moment again on a failure.
  std::mt19937 random(20261216);
  std::uniform_real_distribution<double> moment(0.0, 0.4 * run_seconds);
  int kills = 0, chains = 0, during_checkpoint_write = 0;
  while (kills < 50) {
    const fs::path out = scratch_dir("faults_chain_" + std::to_string(chains));
    std::string history = "chain " + std::to_string(chains) + ":";
    for (int attempt = 0;; ++attempt) {
      ASSERT_LT(attempt, 400) << "no progress; " << history;
      auto args = tiny_run(out);
      const bool resume = fs::exists(out / "checkpoint.h5");
      if (resume) args.insert(args.end(), {"--from", (out / "checkpoint.h5").string()});
      const fs::path log = out / ("log_" + std::to_string(attempt));
      const pid_t pid = start_binary(args, log, 0);
      ASSERT_GT(pid, 0);
      const double wait = kills < 50 ? moment(random) : 1e9;
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait);
      int raw = 0;
      pid_t done = 0;
      while ((done = waitpid(pid, &raw, WNOHANG)) == 0 &&
             std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
      if (done == 0) {  // still running at its moment
        kill(pid, SIGKILL);
        waitpid(pid, &raw, 0);
        ++kills;
        char text[64];
        std::snprintf(text, sizeof text, " kill %d at %.3f s%s;", kills, wait,
                      resume ? " (continued run)" : "");
        history += text;
        for (const auto& entry : fs::directory_iterator(out)) {
          if (entry.path().filename().string().find(".tmp-") != std::string::npos) {
            ++during_checkpoint_write;
            fs::remove(entry.path());
          }
        }
        continue;
      }
      ASSERT_TRUE(WIFEXITED(raw) && WEXITSTATUS(raw) == 0) << history << "\n" << file_text(log);
      break;
    }
    EXPECT_EQ(differences(straight, out), "") << history;
    ++chains;
  }
  std::printf(
      "%d kills -9 in %d chains (%d during a checkpoint write), each chain continued to "
      "the end and compared\n",
      kills, chains, during_checkpoint_write);
}

TEST(FaultInjection, AFileSizeLimitStopsTheRunNamingTheFileAndAContinueCompletesEveryHistory) {
  const fs::path straight = scratch_dir("fsize_straight");
  constexpr double every = 1e-5;  // a row every step: histories longer than a checkpoint
  ASSERT_EQ(run_binary(tiny_run(straight, every), straight / "log").status, 0);
  std::uintmax_t largest_history = 0;
  for (const auto& csv : kHistories)
    largest_history = std::max(largest_history, fs::file_size(straight / csv));
  const std::uintmax_t checkpoint = fs::file_size(straight / "final.h5");
  // The limit falls inside the longest history, above every checkpoint: a history write fails.
  ASSERT_GT(largest_history, checkpoint + 4096) << "the case's histories are too short";
  const rlim_t limit = static_cast<rlim_t>((checkpoint + largest_history) / 2);

  const fs::path out = scratch_dir("fsize_limited");
  const pid_t pid = start_binary(tiny_run(out, every), out / "log", limit);
  const int status = wait_for_exit(pid);
  const std::string message = file_text(out / "log");
  EXPECT_EQ(status, 4) << message;
  EXPECT_NE(message.find("error: cannot write " + out.string()), std::string::npos) << message;
  EXPECT_NE(message.find("file too large"), std::string::npos) << message;
  EXPECT_NE(message.find("last good checkpoint"), std::string::npos) << message;
  EXPECT_EQ(message.find("HDF5"), std::string::npos) << message;  // no library error stack
  // Every history written so far is a prefix of the uninterrupted one: nothing wrong, only less.
  for (const auto& csv : kHistories) {
    const std::string done = file_text(out / csv), whole = file_text(straight / csv);
    EXPECT_EQ(whole.compare(0, done.size(), done), 0) << csv;
  }

  // Room again: continue from the checkpoint the message names.
  const std::string marker = "--from ";
  const auto from = message.find(marker, message.find("continue with:"));
  ASSERT_NE(from, std::string::npos) << message;
  const std::string checkpoint_file =
      message.substr(from + marker.size(), message.find('\n', from) - from - marker.size());
  auto args = tiny_run(out, every);
  args.insert(args.end(), {"--from", checkpoint_file});
  const Result continued = run_binary(args, out / "log2");
  ASSERT_EQ(continued.status, 0) << continued.output;
  EXPECT_EQ(differences(straight, out), "");
}

// A history cut short outside the run (rows lost since its checkpoint) is refused on continuing,
// not restarted empty: the rows before the cut would otherwise be thrown away without a word.
TEST(FaultInjection, AHistoryShorterThanItsCheckpointSaysIsRefusedNotRestartedEmpty) {
  const fs::path out = scratch_dir("short_history");
  ASSERT_EQ(run_binary(tiny_run(out), out / "log").status, 0);
  const std::string whole = file_text(out / "cog.csv");
  ASSERT_GT(whole.size(), 200u);
  std::ofstream(out / "cog.csv", std::ios::binary) << whole.substr(0, 100);
  auto args = tiny_run(out);
  args.insert(args.end(), {"--from", (out / "checkpoint.h5").string()});
  const Result r = run_binary(args, out / "log2");
  EXPECT_EQ(r.status, 4) << r.output;
  EXPECT_NE(r.output.find("cog.csv: it holds 100 bytes"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("rows are missing"), std::string::npos) << r.output;
  EXPECT_EQ(file_text(out / "cog.csv"), whole.substr(0, 100));  // left as it was
}

TEST(FaultInjection, AFailedCheckpointWarnsKeepsTheLastGoodOneAndTheRunFinishes) {
  const fs::path straight = scratch_dir("ckpt_straight");
  constexpr double every = 0.05;  // short histories
  ASSERT_EQ(run_binary(tiny_run(straight, every), straight / "log").status, 0);
  // Under every history, over none of the checkpoints: each checkpoint write fails.
  std::uintmax_t largest_history = 0;
  for (const auto& csv : kHistories)
    largest_history = std::max(largest_history, fs::file_size(straight / csv));
  const std::uintmax_t checkpoint = fs::file_size(straight / "final.h5");
  ASSERT_LT(largest_history + 4096, checkpoint) << "the case's checkpoints are too small";
  const fs::path out = scratch_dir("ckpt_limited");
  const pid_t pid = start_binary(tiny_run(out, every), out / "log",
                                 static_cast<rlim_t>((checkpoint + largest_history) / 2));
  const int status = wait_for_exit(pid);
  const std::string message = file_text(out / "log");
  EXPECT_EQ(status, 0) << message;
  EXPECT_NE(message.find("warning: checkpoint not written, the run goes on"), std::string::npos)
      << message;
  for (const auto& csv : kHistories)
    EXPECT_EQ(file_text(straight / csv), file_text(out / csv)) << csv;
  const Json summary = Json::parse(file_text(out / "summary.json"));
  EXPECT_GT(summary.value("checkpoint_failures", 0), 0) << summary.dump();
  EXPECT_FALSE(fs::exists(out / "checkpoint.h5"));
}

TEST(Resources, ACaseThatCannotFitIsRefusedAtOnceWithItsEstimate) {
  const fs::path out = scratch_dir("oversize");
  const fs::path log = out.parent_path() / "oversize.log";
  const pid_t pid =
      start_binary({"run", std::string(SLOSHSPH_SOURCE_DIR) + "/cases/wingtank_80.json", "--set",
                    "resolution.dx=1e-4", "--out", out.string()},
                   log);
  ASSERT_GT(pid, 0);
  int raw = 0;
  rusage usage{};
  ASSERT_EQ(wait4(pid, &raw, 0, &usage), pid);
  const Result r{WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, file_text(log)};
  EXPECT_EQ(r.status, 2) << r.output;
  // Refused before anything is placed: the 436 GiB case never gets past a few of its MiB
  // (the bound leaves room for a sanitizer build's shadow memory). Its time is in the README.
  EXPECT_LT(usage.ru_maxrss, 1024L * 1024L) << "peak resident KiB; " << r.output;
  EXPECT_NE(r.output.find("/resolution/dx: needs about"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("GiB available"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out / "resolved.json"));
  // Past the index types: refused whatever the memory.
  const Result huge =
      run_binary({"run", std::string(SLOSHSPH_SOURCE_DIR) + "/cases/wingtank_80.json", "--set",
                  "resolution.dx=1e-7", "--out", out.string()},
                 out.parent_path() / "oversize2.log");
  EXPECT_EQ(huge.status, 2) << huge.output;
  EXPECT_NE(huge.output.find("2^31"), std::string::npos) << huge.output;
}

// Whether the process has installed a handler for the signal (SigCgt in /proc/PID/status),
// polled for up to ten seconds.
bool catches_signal_soon(pid_t pid, int signal) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (std::chrono::steady_clock::now() < deadline) {
    std::ifstream status("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    while (std::getline(status, line)) {
      if (line.rfind("SigCgt:", 0) != 0) continue;
      const unsigned long long caught = std::stoull(line.substr(7), nullptr, 16);
      if (caught & (1ULL << (signal - 1))) return true;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  return false;
}

TEST(Signals, SighupWhileSteppingStopsWithACheckpointLikeSigterm) {
  const fs::path out = scratch_dir("sighup");
  // Long enough to be stepping still when the signal comes, with a progress line soon.
  std::vector<std::string> args = tiny_run(out);
  args.insert(args.end(), {"--set", "phases.1.duration=5", "--set", "output.log_interval=0.05"});
  const pid_t pid = start_binary(args, out / "log", 0);
  ASSERT_TRUE(wait_for_text(out / "log", "[gust")) << file_text(out / "log");
  kill(pid, SIGHUP);
  const int status = wait_for_exit(pid);
  const std::string message = file_text(out / "log");
  ASSERT_EQ(status, 128 + SIGHUP) << message;
  EXPECT_NE(message.find("interrupted by signal 1"), std::string::npos) << message;
  EXPECT_NE(message.find("--from " + (out / "checkpoint.h5").string()), std::string::npos)
      << message;
  EXPECT_EQ(Json::parse(file_text(out / "summary.json"))["status"], "interrupted");
}

TEST(Signals, SigintDuringSetUpStopsAtOnceWithTheShellsStatus) {
  // A large fill (about 575,000 particles) takes a good part of a second to place.
  const fs::path out = scratch_dir("sigint_setup");
  const pid_t pid = start_binary(
      {"run", std::string(SLOSHSPH_SOURCE_DIR) + "/cases/wingtank_80.json", "--threads", "1",
       "--set", "resolution.dx=0.0025", "--set", "output={}", "--out", out.string()},
      out / "log", 0);
  // As soon as the process catches SIGINT (its first act in main), well before the set-up's
  // placing of the fill ends.
  ASSERT_TRUE(catches_signal_soon(pid, SIGINT));
  const auto sent = std::chrono::steady_clock::now();
  kill(pid, SIGINT);
  const int status = wait_for_exit(pid);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count();
  const std::string message = file_text(out / "log");
  ASSERT_EQ(message.find("[settle"), std::string::npos) << "the run was already stepping";
  EXPECT_EQ(status, 128 + SIGINT) << message;
  EXPECT_LT(seconds, 1.0) << message;
  EXPECT_FALSE(fs::exists(out / "checkpoint.h5"));
}

}  // namespace
