#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "sloshsph/viz/output_plan.hpp"

#ifdef SLOSHSPH_HAVE_OGG_THEORA
#include <vtkNew.h>
#include <vtkOggTheoraWriter.h>
#include <vtkPNGReader.h>
#endif

extern char** environ;

namespace sloshsph::viz {

namespace {

std::filesystem::path find_on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (!path) return {};
  std::string dirs = path;
  std::size_t start = 0;
  while (start <= dirs.size()) {
    const auto colon = dirs.find(':', start);
    const std::string dir =
        dirs.substr(start, colon == std::string::npos ? std::string::npos : colon - start);
    const auto candidate = std::filesystem::path(dir.empty() ? "." : dir) / program;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  return {};
}

// Runs a program with arguments directly (no shell, so paths need no quoting).
int run_program(const std::filesystem::path& program, const std::vector<std::string>& arguments) {
  std::vector<char*> argv;
  std::string name = program.string();
  argv.push_back(name.data());
  std::vector<std::string> copies = arguments;
  for (auto& a : copies) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t child = 0;
  if (posix_spawn(&child, name.c_str(), nullptr, nullptr, argv.data(), environ) != 0) return -1;
  int status = 0;
  if (waitpid(child, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

long long count_frames(const std::filesystem::path& dir) {
  long long n = 0;
  char name[32];
  for (;; ++n) {
    std::snprintf(name, sizeof name, "frame_%05lld.png", n);
    if (!std::filesystem::exists(dir / name)) return n;
  }
}

}  // namespace

std::string assemble_movie(const std::filesystem::path& dir, int fps) {
  const long long frames = count_frames(dir);
  if (frames == 0) return "movie: no frames to assemble";
  if (const auto ffmpeg = find_on_path("ffmpeg"); !ffmpeg.empty()) {
    const auto movie = dir / "movie.mp4";
    const int status = run_program(
        ffmpeg, {"-nostdin", "-y", "-loglevel", "error", "-framerate", std::to_string(fps), "-i",
                 (dir / "frame_%05d.png").string(), "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v",
                 "libx264", "-pix_fmt", "yuv420p", "-crf", "20", movie.string()});
    if (status == 0)
      return "movie: wrote movie.mp4 (" + std::to_string(frames) + " frames, ffmpeg)";
    return "movie: ffmpeg failed with status " + std::to_string(status);
  }
#ifdef SLOSHSPH_HAVE_OGG_THEORA
  vtkNew<vtkPNGReader> reader;
  vtkNew<vtkOggTheoraWriter> writer;
  writer->SetInputConnection(reader->GetOutputPort());
  writer->SetFileName((dir / "movie.ogv").string().c_str());
  writer->SetRate(fps);
  writer->SetQuality(2);
  char name[32];
  for (long long n = 0; n < frames; ++n) {
    std::snprintf(name, sizeof name, "frame_%05lld.png", n);
    reader->SetFileName((dir / name).string().c_str());
    reader->Update();
    if (n == 0) writer->Start();
    writer->Write();
  }
  writer->End();
  return "movie: wrote movie.ogv (" + std::to_string(frames) +
         " frames, VTK Ogg/Theora; no ffmpeg on PATH)";
#else
  return "movie: not written: no ffmpeg on PATH and this VTK has no Ogg/Theora writer";
#endif
}

}  // namespace sloshsph::viz
