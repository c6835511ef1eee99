// Issue 18's slab decomposition on one rank, where it runs every path of many ranks but the
// messages (migration, halo and gather go through the communicator to no one): the dam break
// stepped decomposed and whole is the same bit for bit, and the schemes whose per-particle passes
// the halo does not carry yet are refused. The MPI program tests/mpi/decomposition_mpi.cpp runs
// the same comparison on 2 and 3 ranks.
#include <gtest/gtest.h>

#include "decomposition_check.hpp"
#include "test_support.hpp"

namespace sloshsph::testing {
namespace {

CaseSpec lennard_jones_dam_break(const std::vector<std::string>& more = {}) {
  std::vector<std::string> overrides = {"walls.model=\"lennard_jones\"", "resolution.dx=0.01"};
  overrides.insert(overrides.end(), more.begin(), more.end());
  return parse(load_case("cases/dam_break.json", overrides));
}

// 300 steps cross 15 reorders (renumbered keys) and several candidate rebuilds.
TEST(Decomposition, OneRankRunIsTheWholeRunBitForBit) {
  const SingleRankCommunicator comm;
  const DecompositionComparison c = compare_decomposed_run(lennard_jones_dam_break(), comm, 300);
  EXPECT_EQ(c.particles, 800u);
  EXPECT_EQ(c.owned, 800u);
  EXPECT_EQ(c.differing, 0u) << c.first_difference;
}

// The renumbering is what keeps a decomposed run in the one-process order: a run that never
// reorders and one that reorders every step both match their one-process twins.
// With Adami walls the halo reaches one support farther: the dummies next to owned particles
// take their pressures from the fluid around them.
TEST(Decomposition, OneRankRunWithAdamiWallsIsTheWholeRunBitForBit) {
  const SingleRankCommunicator comm;
  const DecompositionComparison c = compare_decomposed_run(
      parse(load_case("cases/dam_break.json", {"resolution.dx=0.01"})), comm, 300);
  EXPECT_EQ(c.differing, 0u) << c.first_difference;
}

TEST(Decomposition, OneRankRunMatchesWithAndWithoutReorders) {
  const SingleRankCommunicator comm;
  for (const char* every : {"time.reorder_every=0", "time.reorder_every=1"}) {
    const DecompositionComparison c =
        compare_decomposed_run(lennard_jones_dam_break({every}), comm, 120);
    EXPECT_EQ(c.differing, 0u) << every << ": " << c.first_difference;
  }
}

// A decomposed run stopped mid-phase, checkpointed and continued in a fresh decomposed run
// ends where the whole run ends: the checkpoint's rates reach the rows by particle id.
TEST(Decomposition, OneRankStopCheckpointAndContinueIsTheWholeRunBitForBit) {
  const SingleRankCommunicator comm;
  const DecompositionComparison c = compare_decomposed_restart(
      lennard_jones_dam_break({"phases.0.duration=0.04"}), comm, 250, scratch_dir("restart"));
  EXPECT_GT(c.steps, 400u);
  EXPECT_EQ(c.differing, 0u) << c.first_difference;
}

// The per-particle passes (kernel correction, Antuono's gradients, the viscous scales) on
// Adami walls: the halo one support wider again.
const std::vector<std::string> corrected = {
    "resolution.dx=0.01", "physics.kernel_correction.enabled=true",
    "physics.density_diffusion.formulation=\"antuono\"", "physics.viscous_correction.enabled=true"};

TEST(Decomposition, OneRankRunWithThePerParticlePassesIsTheWholeRunBitForBit) {
  const SingleRankCommunicator comm;
  const DecompositionComparison c =
      compare_decomposed_run(parse(load_case("cases/dam_break.json", corrected)), comm, 200);
  EXPECT_EQ(c.differing, 0u) << c.first_difference;
}

TEST(Decomposition, ShiftingIsRefusedByKey) {
  const SingleRankCommunicator comm;
  SlabDecomposition<2> decomposition(comm);
  const auto refusal_of = [&](const CaseSpec& spec) -> std::string {
    Integrator<2> integrator(spec.model, spec.time, BlowUpGuard<2>{});
    try {
      integrator.set_decomposition(&decomposition);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "accepted";
  };
  EXPECT_EQ(refusal_of(lennard_jones_dam_break()), "accepted");
  EXPECT_EQ(refusal_of(parse(load_case("cases/dam_break.json"))), "accepted");  // Adami walls
  EXPECT_EQ(refusal_of(parse(load_case("cases/dam_break.json", corrected))), "accepted");
  EXPECT_NE(refusal_of(lennard_jones_dam_break({"physics.shifting.enabled=true"}))
                .find("/physics/shifting"),
            std::string::npos);
}

}  // namespace
}  // namespace sloshsph::testing
