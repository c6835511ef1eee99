// Time per stage of a step of the 80 % wing tank at full resolution, on 1 and 2 threads:
// neighbour search (cell list, reorder, Verlet candidates, the list refreshed from them, which
// is all most steps do), density-rate loop, acceleration loop,
// kicks and drift, time-step control and the blow-up guard, and the whole step.
//
//   sloshsph_stage_bench [--case=FILE] [--set=key=value ...] [--settle_steps=N] [benchmark flags]
#include <benchmark/benchmark.h>
#include <omp.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "sloshsph/case.hpp"
#include "sloshsph/integrator.hpp"
#include "sloshsph/run.hpp"

namespace sloshsph {
namespace {

struct BenchOptions {
  std::string case_file = std::string(SLOSHSPH_SOURCE_DIR) + "/cases/wingtank_80.json";
  std::vector<std::string> overrides;
  std::uint64_t settle_steps = 100;
};

// Everything a stage needs, built once: the settled state and the structures over it.
struct StageFixture {
  CaseSpec spec;
  SimulationState<2> state;
  BodyForce<2> body_force;
  CellList<2> fluid_cells;
  CellList<2> wall_cells;
  ParticleSet<2> scratch;
  std::unique_ptr<RateEvaluator<2>> rates;
  std::unique_ptr<Integrator<2>> integrator;
  std::unique_ptr<BoundaryModel<2>> boundary;  // Adami dummy particles, when the case has them
  ParticleSet<2> boundary_fluid;  // a copy of the fluid the boundary stages add their rates to
  BlowUpGuard<2> guard;
  double dt = 0.0;
};

void prepare(StageFixture& f, const BenchOptions& options) {
  Json document = load_json_file(options.case_file);
  for (const auto& o : options.overrides) apply_override(document, o);
  f.spec = parse_case(document, std::filesystem::path(options.case_file).parent_path(),
                      pass_over_in_situ_output());
  {
    // The case's first (damped settling) phase takes the fill off its lattice.
    TankRun run(f.spec);
    if (options.settle_steps > 0) run.run({}, options.settle_steps);  // 0 would mean no limit
    f.state = run.state();
  }
  f.body_force = phase_body_force(f.spec, f.spec.phases.front());
  f.guard.rho0 = f.spec.model.rho0;
  f.guard.max_density_deviation = f.spec.max_density_deviation;
  f.integrator = std::make_unique<Integrator<2>>(f.spec.model, f.spec.time, f.guard);
  f.integrator->set_damping_time(f.spec.phases.front().damping_time);
  f.integrator->initialise(f.state, f.body_force);
  f.dt = f.integrator->stable_dt(f.state);
  f.rates = std::make_unique<RateEvaluator<2>>(f.spec.model);
  f.fluid_cells.build(f.state.fluid.position,
                      f.spec.model.support() + f.integrator->neighbour_skin(),
                      Integrator<2>::fluid_cells_per_support);
  // As the integrator builds them: half a skin wider, so that wall candidates are reused.
  f.wall_cells.build(f.state.walls.position,
                     f.rates->wall_interaction_radius() + 0.5 * f.integrator->neighbour_skin());
  f.rates->build_neighbours(f.state.fluid, f.fluid_cells, f.integrator->neighbour_skin());
  f.boundary =
      std::make_unique<BoundaryModel<2>>(f.spec.model, TaitEos{f.spec.model.rho0, f.spec.model.c0});
  f.boundary->index(f.state.boundary, f.integrator->boundary_reach());
  f.boundary->build_pairs(f.state.fluid.position, f.state.boundary, f.integrator->boundary_reach());
  f.boundary_fluid = f.state.fluid;
  const double n = static_cast<double>(f.state.fluid.size());
  std::printf(
      "stage bench %s: %zu fluid + %zu wall particles after %llu settling steps, %.2f pairs and "
      "%.2f candidates per particle\n",
      f.spec.name.c_str(), f.state.fluid.size(), f.state.walls.size(),
      static_cast<unsigned long long>(options.settle_steps),
      static_cast<double>(f.rates->last_pair_count()) / n,
      static_cast<double>(f.rates->neighbours().candidate_count()) / n);
}

// Registers stage as a benchmark on 1 and 2 threads, counting particles per second.
template <class Stage>
void add_stage(const std::string& name, StageFixture& f, Stage stage) {
  benchmark::RegisterBenchmark(
      name.c_str(),
      [&f, stage](benchmark::State& s) {
        omp_set_num_threads(static_cast<int>(s.range(0)));
        for (auto _ : s) stage(f);
        s.SetItemsProcessed(s.iterations() * static_cast<std::int64_t>(f.state.fluid.size()));
      })
      ->ArgName("threads")
      ->Arg(1)
      ->Arg(2)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
}

void register_stages(StageFixture& f) {
  add_stage("cell_list_build", f, [](StageFixture& x) {
    x.fluid_cells.build(x.state.fluid.position,
                        x.spec.model.support() + x.integrator->neighbour_skin(),
                        Integrator<2>::fluid_cells_per_support);
  });
  add_stage("reorder_by_cell", f, [](StageFixture& x) {
    // Permuting by the current (already sorted) order copies every array like a real reorder.
    x.state.fluid.permute(x.fluid_cells.sorted(), x.scratch);
    benchmark::DoNotOptimize(x.scratch.position.data());
  });
  add_stage("neighbour_candidates_and_list", f, [](StageFixture& x) {
    x.rates->build_neighbours(x.state.fluid, x.fluid_cells, x.integrator->neighbour_skin());
  });
  add_stage("neighbour_list_refresh", f,
            [](StageFixture& x) { x.rates->refresh_neighbours(x.state.fluid); });
  add_stage("density_rate", f, [](StageFixture& x) {
    x.rates->evaluate_density_rate(x.state.fluid, x.body_force.at(0.0));
  });
  add_stage("acceleration", f, [](StageFixture& x) {
    x.rates->evaluate_acceleration(x.state.fluid, x.state.walls, x.wall_cells,
                                   x.body_force.at(0.0));
  });
  // As in a step: after the acceleration on the same list, the density rate reads its kernel
  // factors (PairFactorCache) instead of computing them, as density_rate above does.
  add_stage("density_rate_after_acceleration", f, [](StageFixture& x) {
    x.rates->evaluate_density_rate(x.state.fluid, x.body_force.at(0.0));
  });
  if (f.state.boundary.size() > 0) {
    add_stage("boundary_pairs", f, [](StageFixture& x) {
      x.boundary->build_pairs(x.state.fluid.position, x.state.boundary,
                              x.integrator->boundary_reach());
    });
    add_stage("boundary_extrapolate", f, [](StageFixture& x) {
      x.boundary->extrapolate(x.state.boundary, x.state.fluid, x.body_force.at(0.0));
    });
    add_stage("boundary_density_rate", f, [](StageFixture& x) {
      x.boundary->add_density_rate(x.boundary_fluid, x.state.boundary);
    });
    add_stage("boundary_acceleration", f, [](StageFixture& x) {
      x.boundary->add_acceleration(x.boundary_fluid, x.state.boundary);
    });
  }
  add_stage("half_kick", f, [](StageFixture& x) { x.integrator->half_kick(x.state.fluid, 0.0); });
  add_stage("drift_and_pressure", f,
            [](StageFixture& x) { x.integrator->drift(x.state.fluid, 0.0); });
  add_stage("stable_dt", f,
            [](StageFixture& x) { benchmark::DoNotOptimize(x.integrator->stable_dt(x.state)); });
  add_stage("guard", f, [](StageFixture& x) { x.guard.check(x.state); });
  // Registered last because it advances the state that the stages above time.
  add_stage("full_step", f,
            [](StageFixture& x) { x.integrator->step(x.state, x.body_force, x.dt); });
}

}  // namespace
}  // namespace sloshsph

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  sloshsph::BenchOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value_of = [&](const std::string& flag) { return arg.substr(flag.size()); };
    if (arg.rfind("--case=", 0) == 0) {
      options.case_file = value_of("--case=");
    } else if (arg.rfind("--set=", 0) == 0) {
      options.overrides.push_back(value_of("--set="));
    } else if (arg.rfind("--settle_steps=", 0) == 0) {
      options.settle_steps = std::stoull(value_of("--settle_steps="));
    } else {
      std::fprintf(stderr, "unknown argument %s\n", arg.c_str());
      return 2;
    }
  }
  sloshsph::StageFixture fixture;
  sloshsph::prepare(fixture, options);
  sloshsph::register_stages(fixture);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
