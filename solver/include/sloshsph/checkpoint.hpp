#pragma once
// Checkpoints: the whole state a TankRun needs to continue bit-identically, in an HDF5 file
// whose layout is documented in solver/CHECKPOINT.md. HDF5 stays an implementation detail of
// checkpoint.cpp; nothing here exposes its types.
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "sloshsph/config.hpp"
#include "sloshsph/state.hpp"

namespace sloshsph {

// Raised for unreadable, corrupted, truncated, wrong-version or incompatible checkpoints.
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Bumped whenever the layout or the meaning of a stored quantity changes.
inline constexpr int kCheckpointFormatVersion = 2;  // 2: /run sound_speed

struct PhaseReport {
  std::string name;
  std::vector<double> fill_fractions;  // per compartment at the end of the phase
  // The run's wall time and step count when the phase ended (cumulative, so that a phase
  // continued from a checkpoint needs no phase-start state); -1 when not recorded.
  double wall_seconds_at_end = -1.0;
  long long steps_at_end = -1;
};

struct TriggerState {
  double start = 0.0;
  long long fired = 0;
};

// What a checkpoint holds besides the case, which the restarted run rebuilds from its own file.
// The dimension is the resolved case's "dimension" (2 when absent); positions and vectors are
// stored with Dim components.
template <int Dim>
struct BasicRunSnapshot {
  int format_version = kCheckpointFormatVersion;
  Json resolved_case;  // the case the checkpointed run was resolved from
  SimulationState<Dim> state;
  std::size_t phase_index = 0;       // phase in progress (or next to begin)
  bool phase_started = false;        // false: phase_index has not begun (checkpoint at a phase end)
  std::string phase_name;            // informative; "end" after the last phase
  std::vector<PhaseReport> reports;  // phases already finished
  Json analyzers = Json::object();   // Analyzer::checkpoint_key() -> saved state
  std::vector<TriggerState> observer_triggers;
  double next_checkpoint_time = 0.0;  // on the phase clock
  double wall_seconds = 0.0;          // wall time spent so far
  std::uint64_t steps_run = 0;
};
using RunSnapshot = BasicRunSnapshot<2>;

// Writes to a temporary file beside `file`, syncs it and renames it over `file`, so that a
// crash during the write leaves any earlier checkpoint of that name intact.
template <int Dim>
void write_checkpoint(const std::filesystem::path& file, const BasicRunSnapshot<Dim>& snapshot);

// Throws CheckpointError naming the file and what is wrong with it (a checkpoint of another
// dimension included).
template <int Dim = 2>
BasicRunSnapshot<Dim> read_checkpoint(const std::filesystem::path& file);

// The dimension of the case a checkpoint was written by (its resolved case's "dimension").
int checkpoint_dimension(const std::filesystem::path& file);

// What differs between the checkpointed case and the case about to continue from it, one line
// per difference ("/fill/fraction: checkpoint 0.3, case 0.4"); empty when compatible. Tank
// motion of phases not yet begun may differ (several gusts from one settled fill); geometry,
// resolution, fill, fluid, gravity, walls, particle counts and finished phases' names may not.
template <int Dim>
std::vector<std::string> checkpoint_incompatibilities(const BasicRunSnapshot<Dim>& snapshot,
                                                      const Json& resolved_case,
                                                      std::size_t fluid_particles,
                                                      std::size_t wall_particles);

}  // namespace sloshsph
