// Fuzzes the checkpoint reader: any file is either refused with a CheckpointError naming what
// is wrong, or reads back as a snapshot that can be compared with a case. The bytes go through
// a file because the reader (HDF5) takes a path.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

#include "sloshsph/checkpoint.hpp"

namespace {

// One file per fuzzing process, removed when it exits (it lives in memory under /dev/shm).
struct ScratchFile {
  std::filesystem::path path;
  ScratchFile() {
    // /dev/shm keeps the millions of writes off the disk where it exists.
    const std::filesystem::path dir = std::filesystem::is_directory("/dev/shm")
                                          ? "/dev/shm"
                                          : std::filesystem::temp_directory_path();
    path = dir / ("sloshsph-fuzz-checkpoint-" + std::to_string(::getpid()) + ".h5");
  }
  ~ScratchFile() {
    std::error_code ignored;
    std::filesystem::remove(path, ignored);
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const ScratchFile scratch;
  const std::filesystem::path& file = scratch.path;
  std::FILE* out = std::fopen(file.c_str(), "wb");
  if (out == nullptr) return 0;
  const bool written = std::fwrite(data, 1, size, out) == size;
  if (std::fclose(out) != 0 || !written) return 0;
  try {
    const sloshsph::RunSnapshot snapshot = sloshsph::read_checkpoint(file);
    (void)sloshsph::checkpoint_incompatibilities(
        snapshot, snapshot.resolved_case, snapshot.state.fluid.size(), snapshot.state.walls.size());
  } catch (const sloshsph::CheckpointError& e) {
    if (std::getenv("SLOSHSPH_FUZZ_VERBOSE")) std::fprintf(stderr, "refused: %s\n", e.what());
  }
  return 0;
}
