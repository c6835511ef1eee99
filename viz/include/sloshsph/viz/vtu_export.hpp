#pragma once
// ParaView-readable output: particles_NNNNN.vtu per frame (on several ranks particles_NNNNN.pvtu
// over one piece per rank, particles_NNNNN_R.vtu), walls.vtu once, particles.pvd index.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "sloshsph/view.hpp"

namespace sloshsph::viz {

enum class Compressor { zlib, lz4 };

// Writes particle states as binary, appended, compressed .vtu. The VTK arrays are allocated
// once and refilled in place; they are resized only if the particle count changes.
class ParticleVtuWriter {
 public:
  explicit ParticleVtuWriter(Compressor compressor = Compressor::zlib);
  ~ParticleVtuWriter();
  ParticleVtuWriter(const ParticleVtuWriter&) = delete;
  ParticleVtuWriter& operator=(const ParticleVtuWriter&) = delete;

  // Point data: velocity (3 components, z = 0 in 2-D), pressure, density, compartment, id;
  // field data: TimeValue.
  void write(const FrameState& state, const std::filesystem::path& file);
  // A .pvtu summary naming piece files (relative to it) this writer wrote, which ParaView
  // opens as one data set: the same point arrays, declared from this writer's own.
  void write_summary(const std::filesystem::path& file,
                     const std::vector<std::string>& pieces) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The tank outline and ribs as poly-line cells.
void write_walls_vtu(const SceneInfo& scene, const std::filesystem::path& file);

// A ParaView collection (.pvd) listing one file per time step.
class PvdIndex {
 public:
  struct Entry {
    double time;  // what ParaView shows as time: monotonic over the whole run
    std::string phase;
    double phase_time;  // time on the phase's own clock
    std::string file;   // relative to the .pvd
  };
  void add(Entry entry) { entries_.push_back(std::move(entry)); }
  const std::vector<Entry>& entries() const { return entries_; }
  // Written to a temporary file and renamed, so a killed run always leaves a valid index.
  void write(const std::filesystem::path& file) const;

 private:
  std::vector<Entry> entries_;
};

}  // namespace sloshsph::viz
