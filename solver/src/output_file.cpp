#include "sloshsph/output_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

namespace sloshsph {
namespace {

// Writes all of text to fd, retrying interrupted and short writes; errno on failure.
int write_all(int fd, std::string_view text) {
  const char* data = text.data();
  std::size_t left = text.size();
  while (left > 0) {
    const ssize_t written = ::write(fd, data, left);
    if (written < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    if (written == 0) return EIO;
    data += written;
    left -= static_cast<std::size_t>(written);
  }
  return 0;
}

}  // namespace

OutputError::OutputError(const std::filesystem::path& file, const std::string& reason)
    : std::runtime_error("cannot write " + file.string() + ": " + reason),
      file_(file),
      reason_(reason) {}

std::string system_reason(int error_number) {
  if (error_number == EFBIG) return "file too large (the file-size limit, ulimit -f)";
  return std::strerror(error_number);
}

AppendOnlyFile::~AppendOnlyFile() {
  close();
}

AppendOnlyFile::AppendOnlyFile(AppendOnlyFile&& other) noexcept
    : file_(std::move(other.file_)),
      fd_(std::exchange(other.fd_, -1)),
      bytes_(std::exchange(other.bytes_, 0)) {}

AppendOnlyFile& AppendOnlyFile::operator=(AppendOnlyFile&& other) noexcept {
  if (this != &other) {
    close();
    file_ = std::move(other.file_);
    fd_ = std::exchange(other.fd_, -1);
    bytes_ = std::exchange(other.bytes_, 0);
  }
  return *this;
}

void AppendOnlyFile::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void AppendOnlyFile::create() {
  close();
  fd_ = ::open(file_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw OutputError(file_, system_reason(errno));
  bytes_ = 0;
}

void AppendOnlyFile::reopen_at(std::uint64_t length) {
  close();
  const int fd = ::open(file_.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) throw OutputError(file_, system_reason(errno));
  const off_t size = ::lseek(fd, 0, SEEK_END);
  if (size < 0 || static_cast<std::uint64_t>(size) < length) {
    ::close(fd);
    throw OutputError(file_, "it holds " + std::to_string(size < 0 ? 0 : size) +
                                 " bytes, fewer than the " + std::to_string(length) +
                                 " the checkpoint wrote: rows are missing (continue into a new "
                                 "--out folder, or from an older checkpoint)");
  }
  if (::ftruncate(fd, static_cast<off_t>(length)) != 0 ||
      ::lseek(fd, static_cast<off_t>(length), SEEK_SET) < 0) {
    const int error = errno;
    ::close(fd);
    throw OutputError(file_, system_reason(error));
  }
  fd_ = fd;
  bytes_ = length;
}

void AppendOnlyFile::append(std::string_view text) {
  if (fd_ < 0) throw OutputError(file_, "not open");
  if (const int error = write_all(fd_, text)) throw OutputError(file_, system_reason(error));
  bytes_ += text.size();
}

void write_file_atomically(const std::filesystem::path& file, std::string_view content) {
  std::filesystem::path temporary = file;
  temporary += ".tmp-" + std::to_string(::getpid());
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw OutputError(file, system_reason(errno));
  int error = write_all(fd, content);
  if (error == 0 && ::fsync(fd) != 0) error = errno;
  if (::close(fd) != 0 && error == 0) error = errno;
  if (error == 0 && ::rename(temporary.c_str(), file.c_str()) != 0) error = errno;
  if (error != 0) {
    ::unlink(temporary.c_str());
    throw OutputError(file, system_reason(error));
  }
}

}  // namespace sloshsph
