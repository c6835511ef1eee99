#pragma once
// Batches of `sloshsph run` as child processes of this binary (`sweep`, `converge`): each run
// in its own folder, several at once, SIGINT/SIGTERM forwarded. A folder whose summary.json says
// finished is skipped and one with a checkpoint.h5 continues from it, so running the same
// command again resumes an interrupted batch.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "arguments.hpp"
#include "sloshsph/case.hpp"

namespace sloshsph::app {

// The options every batch command takes besides its own.
struct BatchOptions {
  std::string case_file;
  std::optional<std::filesystem::path> out;
  std::vector<std::string> overrides;  // the user's --set, applied before each run's own
  int jobs = 1;
  int threads = 0;  // per run; 0: the cores shared out between the jobs
};

// Takes the current argument (--out, --set, --jobs, --threads or the case file) into o;
// throws ConfigError naming an unknown option or a bad value.
void take_batch_argument(ArgumentCursor& c, BatchOptions& o);

// A whole number of at least `low` given to `option`; anything else names the option.
int parse_count(const std::string& text, const std::string& option, int low);

// The case file with the user's overrides applied.
Json case_document(const BatchOptions& o);

// The case file with the user's and then `more` overrides, validated as `sloshsph run` will
// (with viz's output keys when viz is built); throws ConfigError.
CaseSpec check_case(const BatchOptions& o, const std::vector<std::string>& more);

struct ChildRun {
  std::string label;  // "0.30", as tabled
  std::string title;  // "fill 0.30", as printed
  std::filesystem::path directory;
  std::vector<std::string> overrides;  // this run's --set, after the user's
  // The run's cost relative to the batch's others (any unit): run_children starts the dearest
  // first, so that the last to finish is a cheap one.
  double expected_cost = 1.0;
  // The run of this batch (its index) whose first phase, a settle, is this run's too: once
  // that run has written settled.h5, this one starts from it instead of settling again (and
  // settles itself if that run ends without one).
  std::optional<std::size_t> settles_with;
  // pending, running, skipped (already finished), finished, failed, interrupted
  std::string state = "pending";
  int exit_status = 0;
  std::optional<Json> summary;
  bool done() const { return state == "finished" || state == "skipped"; }
};

// Runs the batch, `jobs` at a time, into o's folder, dearest first (longest processing time
// first: with 2 jobs and fills 0.2 to 0.9 both finish together, where in the tabled order one
// waits for the other's 0.9 alone), a run that settles with another once that one's settled
// state is written, printing one line per start and end;
// `what` opens the first line ("sweep of CASE over 8 fill levels").
void run_children(const BatchOptions& o, const std::filesystem::path& out, const std::string& what,
                  std::vector<ChildRun>& runs);

// The batch's exit status once its outputs are written: 128 + signal after an interrupt
// (saying how to resume), 1 naming each failed run, else 0.
int batch_exit_status(const std::string& command, const std::vector<ChildRun>& runs);

}  // namespace sloshsph::app
