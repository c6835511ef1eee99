#pragma once
// Checked output: every byte a run writes goes through these, so that a full disk, a file-size
// limit or an I/O error stops the run with one line naming the file and the reason, instead of
// a history that silently ends or a checkpoint that records a length the file never reached.
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace sloshsph {

// A write that did not reach the file. what(): "cannot write FILE: REASON".
class OutputError : public std::runtime_error {
 public:
  OutputError(const std::filesystem::path& file, const std::string& reason);
  const std::filesystem::path& file() const { return file_; }
  const std::string& reason() const { return reason_; }

 private:
  std::filesystem::path file_;
  std::string reason_;
};

// The text of an errno value ("No space left on device").
std::string system_reason(int error_number);

// A file written by appending only, with its length counted from the writes that succeeded
// (never from a stream that may have failed). Each append is one write of the whole text, or an
// OutputError; a partial row left by a failed write lies past bytes() and is cut off by the
// next resume.
class AppendOnlyFile {
 public:
  AppendOnlyFile() = default;
  explicit AppendOnlyFile(std::filesystem::path file) : file_(std::move(file)) {}
  ~AppendOnlyFile();
  AppendOnlyFile(const AppendOnlyFile&) = delete;
  AppendOnlyFile& operator=(const AppendOnlyFile&) = delete;
  AppendOnlyFile(AppendOnlyFile&& other) noexcept;
  AppendOnlyFile& operator=(AppendOnlyFile&& other) noexcept;

  // Creates the file empty (truncating one that exists).
  void create();
  // Opens the file cut back to `length` bytes, for appending after them. The file must hold at
  // least that many: a shorter one has lost rows, which no continue can put back.
  void reopen_at(std::uint64_t length);
  void append(std::string_view text);
  bool is_open() const { return fd_ >= 0; }
  std::uint64_t bytes() const { return bytes_; }
  const std::filesystem::path& path() const { return file_; }
  void close();

 private:
  std::filesystem::path file_;
  int fd_ = -1;
  std::uint64_t bytes_ = 0;
};

// Writes `content` to `file` whole or not at all: a temporary file beside it, written, synced and
// renamed over it. OutputError on any failure (the temporary is removed, an older file stays).
void write_file_atomically(const std::filesystem::path& file, std::string_view content);

}  // namespace sloshsph
