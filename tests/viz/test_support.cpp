#include "test_support.hpp"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace sloshsph::viz::testing {

SceneInfo make_test_scene() {
  SceneInfo scene;
  scene.case_name = "viz-test";
  const double length = 5.0, height = 0.5;
  scene.wall_polylines.push_back(
      {{0, 0, 0}, {length, 0, 0}, {length, height, 0}, {0, height, 0}, {0, 0, 0}});
  for (int rib = 1; rib < 5; ++rib) {
    // Ribs leave a gap at the bottom and top, as the real ones do.
    scene.wall_polylines.push_back({{double(rib), 0.04, 0}, {double(rib), height - 0.04, 0}});
  }
  for (int c = 0; c < 5; ++c) {
    CompartmentInfo info;
    info.name = "C0" + std::to_string(c + 1);
    info.lower = {double(c), 0, 0};
    info.upper = {double(c + 1), height, 0};
    info.outline = {info.lower, {info.upper.x(), 0, 0}, info.upper, {info.lower.x(), height, 0}};
    scene.compartments.push_back(info);
  }
  scene.domain_lower = {-0.1, -0.1, 0};
  scene.domain_upper = {length + 0.1, height + 0.1, 0};
  return scene;
}

ParticleView StoredParticles::view() const {
  ParticleView v;
  v.dim = 2;
  v.count = origin.size();
  v.position = position.data();
  v.velocity = velocity.data();
  v.density = density.data();
  v.pressure = pressure.data();
  v.mass = mass.data();
  v.origin = origin.data();
  v.id = id.data();
  return v;
}

StoredParticles load_stored_particles() {
  const auto file = test_data_dir() / "particles_small.csv";
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot read " + file.string());
  std::string line;
  std::getline(in, line);  // header: x,y,vx,vy,pressure,density,mass,origin,id
  StoredParticles p;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream row(line);
    double x, y, vx, vy, pressure, density, mass;
    std::int32_t origin;
    std::int64_t id;
    row >> x >> y >> vx >> vy >> pressure >> density >> mass >> origin >> id;
    p.position.insert(p.position.end(), {x, y});
    p.velocity.insert(p.velocity.end(), {vx, vy});
    p.pressure.push_back(pressure);
    p.density.push_back(density);
    p.mass.push_back(mass);
    p.origin.push_back(origin);
    p.id.push_back(id);
  }
  return p;
}

FrameState make_frame(const StoredParticles& particles, const SceneInfo& scene, double time,
                      const std::string& phase) {
  FrameState state;
  state.time = time;
  state.phase = phase;
  state.fluid = particles.view();
  state.compartment_mass.assign(scene.compartments.size(), 0.0);
  double total = 0.0;
  for (std::size_t i = 0; i < particles.origin.size(); ++i) {
    const double x = particles.position[2 * i], y = particles.position[2 * i + 1];
    for (std::size_t c = 0; c < scene.compartments.size(); ++c) {
      const auto& info = scene.compartments[c];
      if (x >= info.lower.x() && x < info.upper.x()) state.compartment_mass[c] += particles.mass[i];
    }
    state.centre_of_gravity += Eigen::Vector3d(x, y, 0) * particles.mass[i];
    total += particles.mass[i];
  }
  if (total > 0) state.centre_of_gravity /= total;
  return state;
}

std::filesystem::path test_data_dir() {
  return SLOSHSPH_VIZ_TEST_DATA;
}
std::filesystem::path baseline_dir() {
  return SLOSHSPH_VIZ_BASELINES;
}

std::filesystem::path scratch_dir(const std::string& name) {
  const auto dir = std::filesystem::path(SLOSHSPH_VIZ_SCRATCH) / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace sloshsph::viz::testing

namespace sloshsph::viz::testing {

namespace {
// Every test in these executables renders as it would on a head-less node: no X display.
const bool display_unset = [] {
  unsetenv("DISPLAY");
  return true;
}();
}  // namespace

bool images_match(const ImageDifference& difference, double max_fraction) {
  return difference.same_size && difference.fraction_differing <= max_fraction;
}

bool updating_baselines() {
  const char* flag = std::getenv("SLOSHSPH_UPDATE_BASELINES");
  return flag && std::string(flag) == "1";
}

ImageDifference compare_with_baseline(const Image& image, const std::string& name) {
  const auto baseline = baseline_dir() / (name + ".png");
  if (updating_baselines()) {
    write_png(image, baseline);
    return compare_images(image, image);
  }
  if (!std::filesystem::exists(baseline)) {
    throw std::runtime_error("no baseline " + baseline.string() +
                             " (run the tests with SLOSHSPH_UPDATE_BASELINES=1 to create it)");
  }
  ImageDifference difference = compare_images(image, read_png(baseline));
  if (!images_match(difference)) {
    const auto dir = std::filesystem::path(SLOSHSPH_VIZ_SCRATCH) / "failed";
    std::filesystem::create_directories(dir);
    write_png(image, dir / (name + ".actual.png"));
    if (difference.same_size) write_png(difference.difference, dir / (name + ".difference.png"));
  }
  return difference;
}

}  // namespace sloshsph::viz::testing
