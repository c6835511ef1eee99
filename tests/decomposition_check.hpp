#pragma once
// Issue 18's determinism check, shared by the one-rank unit test and the MPI program: a case's
// first phase stepped by one process and by a decomposition over the communicator's ranks, then
// every fluid array of the gathered decomposed state compared with the one-process state, bit
// for bit.
#include <atomic>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>

#include "sloshsph/case.hpp"
#include "sloshsph/checkpoint.hpp"
#include "sloshsph/communicator.hpp"
#include "sloshsph/decomposition.hpp"
#include "sloshsph/integrator.hpp"
#include "sloshsph/run.hpp"

namespace sloshsph::testing {

struct DecompositionComparison {
  std::size_t particles = 0;
  std::size_t steps = 0;
  double time = 0.0;
  std::size_t migrated = 0;      // particles sent to another rank, all steps, this rank
  std::size_t largest_halo = 0;  // halo rows on this rank
  std::size_t owned = 0;         // owned rows on this rank after the last step
  std::size_t halo_bytes = 0;    // one halo update after the drift, this rank, last step
  std::size_t differing = 0;     // rank 0: array elements that differ (0: bit for bit)
  std::string first_difference;  // rank 0
};

// Bytes of every element of every array of the two sets (sizes included).
inline std::size_t count_differences(const ParticleSet<2>& a, const ParticleSet<2>& b,
                                     std::string& first) {
  if (a.size() != b.size()) {
    first = "particle counts " + std::to_string(a.size()) + " and " + std::to_string(b.size());
    return 1;
  }
  std::size_t differing = 0;
  int array = 0;
  for_each_array(
      [&](const auto& x, const auto& y) {
        for (std::size_t i = 0; i < x.size(); ++i) {
          if (std::memcmp(&x[i], &y[i], sizeof(x[i])) == 0) continue;
          if (differing++ == 0) {
            first = "array " + std::to_string(array) + " (for_each_array's order), row " +
                    std::to_string(i) + ", particle id " + std::to_string(b.id[i]);
          }
        }
        ++array;
      },
      a, b);
  return differing;
}

inline DecompositionComparison compare_decomposed_run(
    const CaseSpec& spec, const Communicator& comm, std::size_t steps,
    SlabBalance balance = SlabBalance::particle_count) {
  const TankRun scene(spec);
  const BodyForce<2> force = phase_body_force<2>(spec, spec.phases.front());
  BlowUpGuard<2> guard;
  guard.rho0 = spec.model.rho0;

  SimulationState<2> whole = scene.state();
  Integrator<2> one(spec.model, spec.time, guard);
  one.initialise(whole, force);
  for (std::size_t k = 0; k < steps; ++k) one.step(whole, force, one.stable_dt(whole));

  DecompositionComparison out;
  out.particles = whole.fluid.size();
  out.steps = steps;
  out.time = whole.time;
  SimulationState<2> part = scene.state();
  SlabDecomposition<2> decomposition(comm, balance);
  decomposition.adopt(part.fluid);
  Integrator<2> many(spec.model, spec.time, guard);
  many.set_decomposition(&decomposition);
  many.initialise(part, force);
  for (std::size_t k = 0; k < steps; ++k) {
    many.step(part, force, many.stable_dt(part));
    out.largest_halo = std::max(out.largest_halo, decomposition.halo_count());
  }
  out.migrated = decomposition.migrated();
  out.owned = decomposition.owned_count();
  out.halo_bytes = decomposition.halo_update_bytes();
  const ParticleSet<2> gathered = decomposition.gather(part.fluid);
  if (comm.rank() == 0) {
    out.differing = count_differences(gathered, whole.fluid, out.first_difference);
    if (std::memcmp(&part.time, &whole.time, sizeof(double)) != 0 ||
        part.max_compression != whole.max_compression || part.step != whole.step) {
      out.differing += 1;
      std::ostringstream s;
      s << "clocks: t " << part.time << " against " << whole.time << ", compression "
        << part.max_compression << " against " << whole.max_compression;
      if (out.first_difference.empty()) out.first_difference = s.str();
    }
  }
  return out;
}

// The case run whole, and run decomposed over comm's ranks with a stop (as a signal makes one)
// after stop_after steps, its checkpoint (written by rank 0 into directory), and a continue
// from it in a fresh decomposed run. Rank 0 compares the continued run's final fluid and wall
// forces with the whole run's, bit for bit.
inline DecompositionComparison compare_decomposed_restart(const CaseSpec& spec,
                                                          const Communicator& comm,
                                                          std::uint64_t stop_after,
                                                          const std::filesystem::path& directory) {
  TankRun whole(spec);
  whole.run();

  DecompositionComparison out;
  out.particles = whole.fill_particles();
  out.steps = whole.state().step;
  out.time = whole.state().time;
  {
    TankRun first(spec);
    first.decompose(comm);
    std::atomic<bool> stop{false};
    first.set_stop_flag(&stop);
    first.set_checkpoint_plan({directory, 0.0, {}});
    ProgressCallback progress;
    if (comm.rank() == 0) {
      progress = [&](const ProgressInfo& info) { stop = info.step >= stop_after; };
    }
    if (first.run(progress)) throw std::logic_error("the run finished before its stop");
  }
  comm.any(false);  // every rank waits for rank 0's checkpoint
  TankRun second(spec);
  second.decompose(comm);
  second.restore(read_checkpoint<2>(directory / "checkpoint.h5"));
  second.run();
  out.migrated = second.decomposition()->migrated();
  out.owned = second.decomposition()->owned_count();
  out.largest_halo = second.decomposition()->halo_count();
  if (comm.rank() == 0) {
    const SimulationState<2>& continued = second.global_state();
    out.differing = count_differences(continued.fluid, whole.state().fluid, out.first_difference);
    for (std::size_t w = 0; w < whole.state().walls.size(); ++w) {
      const Vec<2>& a = continued.walls.wall_force[w];
      const Vec<2>& b = whole.state().walls.wall_force[w];
      if (std::memcmp(&a, &b, sizeof a) == 0) continue;
      if (out.differing++ == 0) out.first_difference = "wall force " + std::to_string(w);
    }
    if (continued.step != whole.state().step || continued.time != whole.state().time) {
      if (out.differing++ == 0) out.first_difference = "the clocks";
    }
  }
  return out;
}

}  // namespace sloshsph::testing
