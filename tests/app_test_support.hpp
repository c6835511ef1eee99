#pragma once
// Helpers for the tests that run the sloshsph binary as a user does and read what it wrote.
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "test_files.hpp"

namespace sloshsph::app_testing {

namespace fs = std::filesystem;
using Json = nlohmann::json;

inline const std::string kBinary = SLOSHSPH_BINARY;

// A fresh, empty folder under the system's temporary folder, one per build of the binary so
// that checkouts side by side do not share it.
inline fs::path scratch_dir(const std::string& name) {
  const std::string build = std::to_string(std::hash<std::string>{}(kBinary) % 100000);
  const auto dir = fs::temp_directory_path() / ("sloshsph_app_test_" + build + "_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

using sloshsph::testing::csv_rows;
using sloshsph::testing::file_text;

// Built by appending: GCC 12 warns falsely (-Wrestrict) about "'" + s + "'" here.
inline std::string quote(const std::string& s) {
  std::string quoted(1, '\'');
  quoted.append(s).push_back('\'');
  return quoted;
}

struct Result {
  int status = -1;
  std::string output;
};

// Runs the binary with its stdout and stderr captured.
inline Result run_binary(const std::vector<std::string>& args, const fs::path& log) {
  std::string command = quote(kBinary);
  for (const auto& a : args) command.append(" ").append(quote(a));
  command.append(" > ").append(quote(log.string())).append(" 2>&1");
  const int raw = std::system(command.c_str());
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, file_text(log)};
}

// Starts the binary in the background with its stdout and stderr going to log and, if
// file_size_limit > 0, that limit on the size of every file it writes (RLIMIT_FSIZE).
inline pid_t start_binary(const std::vector<std::string>& args, const fs::path& log,
                          rlim_t file_size_limit = 0) {
  const pid_t pid = fork();
  if (pid == 0) {
    if (file_size_limit > 0) {
      const rlimit limit{file_size_limit, file_size_limit};
      setrlimit(RLIMIT_FSIZE, &limit);
    }
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    ::close(fd);
    std::vector<char*> argv = {const_cast<char*>(kBinary.c_str())};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(kBinary.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

// Waits until the file holds the text (false after a minute without).
inline bool wait_for_text(const fs::path& file, const std::string& text) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (file_text(file).find(text) == std::string::npos) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

// The exit status of a started process (-1 when a signal ended it).
inline int wait_for_exit(pid_t pid) {
  int raw = 0;
  waitpid(pid, &raw, 0);
  return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
}

}  // namespace sloshsph::app_testing
