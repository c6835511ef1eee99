#pragma once
// Shared fixtures for the viz tests: a small test tank and a stored particle state.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "sloshsph/view.hpp"

namespace sloshsph::viz::testing {

// Test tank: 5 m x 0.5 m, ribs every metre, compartments C01..C05.
SceneInfo make_test_scene();

// The ~200 particles of tests/viz/data/particles_small.csv (in C02..C04), kept as arrays.
struct StoredParticles {
  std::vector<double> position, velocity, density, pressure, mass;
  std::vector<std::int32_t> origin;
  std::vector<std::int64_t> id;
  ParticleView view() const;
};
StoredParticles load_stored_particles();

// A frame of the stored state at time t, with the compartment masses filled in.
FrameState make_frame(const StoredParticles& particles, const SceneInfo& scene, double time,
                      const std::string& phase);

std::filesystem::path test_data_dir();
std::filesystem::path baseline_dir();
// Fresh, empty scratch folder for one test.
std::filesystem::path scratch_dir(const std::string& name);

}  // namespace sloshsph::viz::testing

#include "sloshsph/viz/image.hpp"

namespace sloshsph::viz::testing {

// Passes when at most max_fraction of the pixels differ beyond the per-pixel tolerance.
bool images_match(const ImageDifference& difference, double max_fraction = 0.001);

// Compares `image` with baseline/<name>.png. With SLOSHSPH_UPDATE_BASELINES=1 it rewrites the
// baseline instead. On a mismatch it writes <name>.actual.png and <name>.difference.png into
// the scratch folder and returns the comparison for the caller's assertion.
ImageDifference compare_with_baseline(const Image& image, const std::string& name);
bool updating_baselines();

}  // namespace sloshsph::viz::testing
