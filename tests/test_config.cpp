#include <gtest/gtest.h>

#include <fstream>

#include "sloshsph/case.hpp"
#include "sloshsph/config.hpp"

namespace sloshsph {
namespace {

Json minimal_case() {
  return Json::parse(R"({
    "name": "t",
    "geometry": {"type": "box", "width": 1.0, "height": 0.5},
    "fill": {"blocks": [{"lower": [0, 0], "upper": [0.5, 0.25]}]},
    "resolution": {"dx": 0.05},
    "phases": [{"name": "run", "duration": 0.1}]
  })");
}

std::string error_path(const Json& document, const std::filesystem::path& case_dir = ".") {
  try {
    parse_case(document, case_dir);
  } catch (const ConfigError& e) {
    return e.path();
  }
  return "";
}

TEST(Config, MinimalCaseResolvesWithDefaultsAndDerivedValues) {
  const CaseSpec spec = parse_case(minimal_case(), ".");
  EXPECT_DOUBLE_EQ(spec.model.rho0, 817.0);
  EXPECT_DOUBLE_EQ(spec.model.h, 1.3 * 0.05);
  EXPECT_GT(spec.model.c0, 0.0);
  EXPECT_TRUE(spec.resolved["sound_speed"].contains("resolved_c0"));
  EXPECT_EQ(spec.resolved["fluid"]["viscosity"].get<double>(), 2.2e-3);
  // compression estimate (v / c0)^2 stays under 1 %
  EXPECT_LT(spec.resolved["sound_speed"]["expected_compression"].get<double>(), 0.01);
}

TEST(Config, InSituOutputKeysPassOnlyWhereAskedTo) {
  Json d = minimal_case();
  d["output"]["frames"] = Json::parse(R"({"every": 0.05})");
  d["output"]["vtu"] = Json::parse(R"({"every": 0.25})");
  // Without a hook nobody owns them: unknown keys, named.
  EXPECT_EQ(error_path(d), "/output/frames");
  // The pass-over hook takes them as given into the resolved case...
  const CaseSpec spec = parse_case(d, ".", pass_over_in_situ_output());
  EXPECT_EQ(spec.resolved["output"]["vtu"]["every"].get<double>(), 0.25);
  // ...and nothing else: a misspelt key is still an error.
  d["output"]["framez"] = Json::object();
  try {
    parse_case(d, ".", pass_over_in_situ_output());
    ADD_FAILURE() << "output.framez was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), "/output/framez");
  }
}

TEST(Config, UnknownKeyIsNamedWithItsPath) {
  Json d = minimal_case();
  d["resolution"]["dxx"] = 1.0;
  EXPECT_EQ(error_path(d), "/resolution/dxx");
  d = minimal_case();
  d["colour"] = "red";
  EXPECT_EQ(error_path(d), "/colour");
}

TEST(Config, WrongTypeAndOutOfRangeAreNamed) {
  Json d = minimal_case();
  d["resolution"]["dx"] = "small";
  EXPECT_EQ(error_path(d), "/resolution/dx");
  d = minimal_case();
  d["resolution"]["dx"] = -1.0;
  EXPECT_EQ(error_path(d), "/resolution/dx");
  d = minimal_case();
  d["phases"][0]["duration"] = 0;
  EXPECT_EQ(error_path(d), "/phases/0/duration");
  d = minimal_case();
  d["resolution"]["kernel"] = "gaussian";
  EXPECT_EQ(error_path(d), "/resolution/kernel");
  d = minimal_case();
  d["geometry"] = {{"type", "wing_tank"}, {"gap_fraction", 0.2}};
  EXPECT_EQ(error_path(d), "/geometry/gap_fraction");
}

TEST(Config, SoundSpeedChangesWithinAPhaseResolveAndAreChecked) {
  Json d = minimal_case();
  d["phases"][0]["sound_speed"] = Json::parse(
      R"({"c0": 50, "changes": [{"at": 0.04, "expected_max_speed": 2}, {"at": 0.07, "c0": 30}]})");
  const CaseSpec spec = parse_case(d, ".");
  const PhaseSpec& phase = spec.phases[0];
  ASSERT_EQ(phase.sound_speed_changes.size(), 2u);
  EXPECT_DOUBLE_EQ(phase.sound_speed_changes[0].sound_speed, 20.0);  // factor 10 x 2 m/s
  EXPECT_EQ(spec.resolved["phases"][0]["sound_speed"]["changes"][0]["resolved_c0"], 20.0);
  EXPECT_EQ(phase.sound_speed_at(0.0), 50.0);
  EXPECT_EQ(phase.sound_speed_at(0.0399), 50.0);
  EXPECT_EQ(phase.sound_speed_at(0.04), 20.0);  // a change applies from its time on
  EXPECT_EQ(phase.sound_speed_at(0.08), 30.0);
  EXPECT_EQ(phase.next_stop_after(0.0), 0.04);
  EXPECT_EQ(phase.next_stop_after(0.04), 0.07);
  EXPECT_EQ(phase.next_stop_after(0.07), 0.1);  // the phase's end

  d["phases"][0]["sound_speed"]["changes"][1]["at"] = 0.03;  // before the change before it
  EXPECT_EQ(error_path(d), "/phases/0/sound_speed/changes/1/at");
  d["phases"][0]["sound_speed"]["changes"][1] = Json::parse(R"({"at": 0.07})");
  EXPECT_EQ(error_path(d), "/phases/0/sound_speed/changes/1");  // neither c0 nor a speed
  d["phases"][0]["sound_speed"]["changes"][1] = Json::parse(R"({"at": 0.07, "c00": 30})");
  EXPECT_EQ(error_path(d), "/phases/0/sound_speed/changes/1");
  // One past the phase's end (a shortened run) never happens.
  d["phases"][0]["sound_speed"]["changes"][1] = Json::parse(R"({"at": 5, "c0": 30})");
  const CaseSpec shortened = parse_case(d, ".");
  EXPECT_EQ(shortened.phases[0].sound_speed_at(0.1), 20.0);
  EXPECT_EQ(shortened.phases[0].next_stop_after(0.05), 0.1);
}

TEST(Config, ExpectedOutcomeOfAStressCaseIsCheckedAndNamed) {
  Json d = minimal_case();
  d["validation"] = Json::parse(R"({"suite": "stress", "metric": "stability"})");
  EXPECT_TRUE(parse_case(d, ".").validation.expect.finishes());  // default: finish
  d["validation"]["expect"] = "finish";
  EXPECT_TRUE(parse_case(d, ".").validation.expect.finishes());
  d["validation"]["expect"] = Json::parse(R"({"guard_stop": "compression", "phase": "run",
                                             "after": 0.05})");
  const ExpectedOutcome e = parse_case(d, ".").validation.expect;
  EXPECT_FALSE(e.finishes());
  EXPECT_EQ(e.guard_stop, "compression");
  EXPECT_EQ(e.phase, "run");
  EXPECT_EQ(e.after, 0.05);

  auto path_with = [&](const Json& expect, const char* suite = "stress") {
    Json bad = d;
    bad["validation"]["expect"] = expect;
    bad["validation"]["suite"] = suite;
    return error_path(bad);
  };
  EXPECT_EQ(path_with("finished"), "/validation/expect");
  EXPECT_EQ(path_with(3), "/validation/expect");
  EXPECT_EQ(path_with(Json::parse(R"({"guard_stop": "speed", "phase": "run"})")),
            "/validation/expect/guard_stop");
  EXPECT_EQ(path_with(Json::parse(R"({"phase": "run"})")), "/validation/expect/guard_stop");
  EXPECT_EQ(path_with(Json::parse(R"({"guard_stop": "domain", "phase": "gust"})")),
            "/validation/expect/phase");
  EXPECT_EQ(path_with(Json::parse(R"({"guard_stop": "domain", "phase": "run", "after": 0.2})")),
            "/validation/expect/after");
  EXPECT_EQ(path_with(Json::parse(R"({"guard_stop": "domain", "phase": "run", "at": 0.01})")),
            "/validation/expect/at");
  // Validation cases must finish.
  EXPECT_EQ(path_with(Json::parse(R"({"guard_stop": "domain", "phase": "run"})"), "validation"),
            "/validation/expect");
}

TEST(Config, NumericalSchemesResolveAndBadChoicesAreNamed) {
  // Defaults: the reference method (Monaghan alpha, no diffusion, no correction).
  const CaseSpec plain = parse_case(minimal_case(), ".");
  EXPECT_FALSE(plain.model.riemann);
  EXPECT_FALSE(plain.model.kernel_correction);
  EXPECT_FALSE(plain.model.density_diffusion);
  EXPECT_EQ(plain.model.diffusion_form, DiffusionForm::antuono);
  EXPECT_EQ(plain.resolved["physics"]["dissipation"], "artificial_viscosity");
  EXPECT_EQ(plain.resolved["physics"]["density_diffusion"]["formulation"], "antuono");
  EXPECT_EQ(plain.resolved["physics"]["kernel_correction"]["full_above"], 0.75);
  EXPECT_EQ(plain.resolved["physics"]["kernel_correction"]["form"], "mean");
  EXPECT_EQ(plain.model.correction_form, CorrectionForm::mean);

  Json d = minimal_case();
  d["physics"] = Json::parse(R"({"dissipation": "riemann", "riemann_limiter": 2.0,
      "density_diffusion": {"enabled": true, "formulation": "molteni_colagrossi"},
      "kernel_correction": {"enabled": true, "full_above": 0.8, "none_below": 0.6,
                            "form": "reverse"}})");
  const CaseSpec schemes = parse_case(d, ".");
  EXPECT_TRUE(schemes.model.riemann);
  EXPECT_EQ(schemes.model.alpha, 0.0);
  EXPECT_EQ(schemes.model.riemann_limiter, 2.0);
  EXPECT_EQ(schemes.model.diffusion_form, DiffusionForm::molteni_colagrossi);
  EXPECT_TRUE(schemes.model.kernel_correction);
  EXPECT_EQ(schemes.model.correction_none_below, 0.6);
  EXPECT_EQ(schemes.model.correction_form, CorrectionForm::reverse);

  d = minimal_case();
  d["physics"]["dissipation"] = "riemann";
  d["physics"]["artificial_viscosity"] = 0.1;
  EXPECT_EQ(error_path(d), "/physics/artificial_viscosity");
  d["physics"]["artificial_viscosity"] = 0.0;
  EXPECT_EQ(error_path(d), "");
  d = minimal_case();
  d["physics"]["dissipation"] = "roe";
  EXPECT_EQ(error_path(d), "/physics/dissipation");
  d = minimal_case();
  d["physics"]["density_diffusion"]["formulation"] = "fourtakas";
  EXPECT_EQ(error_path(d), "/physics/density_diffusion/formulation");
  d = minimal_case();
  d["physics"]["kernel_correction"] = Json::parse(R"({"full_above": 0.6, "none_below": 0.7})");
  EXPECT_EQ(error_path(d), "/physics/kernel_correction/none_below");
  d = minimal_case();
  d["physics"]["shifting"] = Json::parse(R"({"enabled": true, "coefficient": 0})");
  EXPECT_EQ(error_path(d), "/physics/shifting/coefficient");
  d["physics"]["shifting"]["coefficient"] = 1.5;
  EXPECT_TRUE(parse_case(d, ".").model.shifting);
  d = minimal_case();
  d["physics"]["kernel_correction"]["form"] = "symmetric";
  EXPECT_EQ(error_path(d), "/physics/kernel_correction/form");
  d = minimal_case();
  d["physics"]["kernel_correction"]["blend"] = 1;
  EXPECT_EQ(error_path(d), "/physics/kernel_correction/blend");
  // The continuity correction: plain by default, echoed; the others need the correction.
  EXPECT_EQ(plain.resolved["physics"]["kernel_correction"]["continuity"], "plain");
  EXPECT_EQ(plain.model.continuity_correction, ContinuityCorrection::none);
  d = minimal_case();
  d["physics"]["kernel_correction"] = Json::parse(R"({"continuity": "consistent"})");
  EXPECT_EQ(error_path(d), "/physics/kernel_correction/continuity");
  d["physics"]["kernel_correction"]["enabled"] = true;
  EXPECT_EQ(parse_case(d, ".").model.continuity_correction, ContinuityCorrection::consistent);
  d["physics"]["kernel_correction"]["continuity"] = "conjugate";
  EXPECT_EQ(parse_case(d, ".").model.continuity_correction, ContinuityCorrection::conjugate);
  d["physics"]["kernel_correction"]["continuity"] = true;
  EXPECT_EQ(error_path(d), "/physics/kernel_correction/continuity");
  // The wall Riemann term: off by default, echoed; it needs Adami walls and the Riemann
  // dissipation, and says which is missing.
  EXPECT_EQ(plain.resolved["walls"]["riemann"], false);
  EXPECT_FALSE(plain.model.wall_riemann);
  d = minimal_case();
  d["walls"] = Json::parse(R"({"riemann": true})");
  EXPECT_EQ(error_path(d), "/walls/riemann");  // Lennard-Jones walls
  d["walls"]["model"] = "adami";
  EXPECT_EQ(error_path(d), "/walls/riemann");  // Monaghan's alpha
  d["physics"]["dissipation"] = "riemann";
  d["physics"]["artificial_viscosity"] = 0.0;
  EXPECT_TRUE(parse_case(d, ".").model.wall_riemann);
  d["walls"]["riemann"] = 1;
  EXPECT_EQ(error_path(d), "/walls/riemann");

  EXPECT_FALSE(plain.model.viscous_correction);
  EXPECT_EQ(plain.resolved["physics"]["viscous_correction"]["full_above"], 0.95);
  d = minimal_case();
  d["physics"]["viscous_correction"] = Json::parse(R"({"enabled": true, "none_below": 0.9})");
  const CaseSpec viscous = parse_case(d, ".");
  EXPECT_TRUE(viscous.model.viscous_correction);
  EXPECT_EQ(viscous.model.viscous_correction_none_below, 0.9);
  d["physics"]["viscous_correction"]["none_below"] = 0.96;  // above full_above
  EXPECT_EQ(error_path(d), "/physics/viscous_correction/none_below");
  d = minimal_case();
  d["physics"]["viscous_correction"]["enabled"] = "yes";
  EXPECT_EQ(error_path(d), "/physics/viscous_correction/enabled");
}

// The adaptive Verlet skin is on unless a case turns it off, echoed in resolved.json, and a
// value that is not a boolean is named.
TEST(Config, AdaptiveSkinResolvesAndABadValueIsNamed) {
  const CaseSpec spec = parse_case(minimal_case(), ".");
  EXPECT_TRUE(spec.time.adaptive_skin);
  EXPECT_EQ(spec.resolved["time"]["adaptive_skin"], true);
  Json d = minimal_case();
  d["time"]["adaptive_skin"] = false;
  EXPECT_FALSE(parse_case(d, ".").time.adaptive_skin);
  d["time"]["adaptive_skin"] = "yes";
  EXPECT_EQ(error_path(d), "/time/adaptive_skin");
}

TEST(Config, MissingRequiredKeyIsNamed) {
  Json d = minimal_case();
  d["resolution"].erase("dx");
  EXPECT_EQ(error_path(d), "/resolution/dx");
  d = minimal_case();
  d.erase("phases");
  EXPECT_EQ(error_path(d), "/phases");
}

TEST(Config, ErrorMessageSaysWhatWasExpected) {
  Json d = minimal_case();
  d["resolution"]["h_over_dx"] = 10.0;
  try {
    parse_case(d, ".");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("[1, 3]"), std::string::npos) << e.what();
  }
}

TEST(Config, NullIsRefusedNamingItsKeyAndSetNullTakesTheKeyOut) {
  Json d = minimal_case();
  d["resolution"]["h_over_dx"] = nullptr;
  EXPECT_EQ(error_path(d), "/resolution/h_over_dx");
  try {
    parse_case(d, ".");
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("null is not a value"), std::string::npos) << e.what();
  }
  apply_override(d, "resolution.h_over_dx=null");
  EXPECT_FALSE(d["resolution"].contains("h_over_dx"));
  EXPECT_EQ(error_path(d), "");
  EXPECT_THROW(apply_override(d, "fill.blocks.0=null"), ConfigError);
}

TEST(Config, SmoothingLengthsThatLeaveTooFewNeighboursAreRefused) {
  for (const double h_over_dx : {0.5, 0.9}) {
    Json d = minimal_case();
    d["resolution"]["h_over_dx"] = h_over_dx;
    EXPECT_EQ(error_path(d), "/resolution/h_over_dx") << h_over_dx;
  }
  Json d = minimal_case();
  d["resolution"]["h_over_dx"] = 1.0;
  EXPECT_EQ(error_path(d), "");
}

// An acceleration table's columns are read by their header names, and a header that does not
// name exactly t, a_span and a_normal (e.g. a file written for another tool) is refused.
TEST(Config, AccelerationTableColumnsAreReadByNameAndABadHeaderIsRefused) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / "sloshsph_config_tables";
  std::filesystem::create_directories(dir);
  auto case_with_table = [&](const std::string& text) {
    std::ofstream(dir / "table.csv") << text;
    Json d = minimal_case();
    d["phases"][0]["tank_acceleration"] = {{"table", "table.csv"}};
    return d;
  };
  // Swapped columns, named: a_normal is the second column here.
  const CaseSpec spec = parse_case(case_with_table("t, a_normal, a_span\n0, 5, 1\n1, 7, 3\n"), dir);
  EXPECT_DOUBLE_EQ(spec.phases[0].normal->value(0.5), 6.0);
  EXPECT_DOUBLE_EQ(spec.phases[0].span->value(0.5), 2.0);
  for (const char* bad :
       {"time,span,normal\n0,1,2\n", "t,a_span\n0,1\n", "t,a_span,a_normal,extra\n0,1,2,3\n",
        "0,1,2\n1,2,3\n", "t,a_span,a_normal\n0,1,x\n", "t,a_span,a_normal\n0,1,2,3\n",
        "t,a_span,a_normal\n0,1,nan\n", "t,t,a_normal\n0,1,2\n"}) {
    EXPECT_EQ(error_path(case_with_table(bad), dir), "/phases/0/tank_acceleration/table") << bad;
  }
}

TEST(Config, OverridesSetNestedKeysAndParseValues) {
  Json d = minimal_case();
  apply_override(d, "resolution.dx=0.025");
  apply_override(d, "phases.0.name=gust");
  apply_override(d, "physics.density_diffusion.enabled=true");
  EXPECT_DOUBLE_EQ(d["resolution"]["dx"].get<double>(), 0.025);
  EXPECT_EQ(d["phases"][0]["name"].get<std::string>(), "gust");
  EXPECT_TRUE(d["physics"]["density_diffusion"]["enabled"].get<bool>());
  EXPECT_THROW(apply_override(d, "novalue"), ConfigError);
  EXPECT_THROW(apply_override(d, "phases.3.name=x"), ConfigError);
}

}  // namespace

// A dam-break experiment names a probe that exists and a band around its median; the
// lattice choice is one of two.
TEST(Config, ExperimentAndLatticeKeysAreChecked) {
  std::ifstream in(std::string(SLOSHSPH_SOURCE_DIR) + "/cases/validation/dam_break_lobovsky.json");
  const Json lobovsky = Json::parse(in);
  EXPECT_EQ(error_path(lobovsky), "");
  Json d = lobovsky;
  d["validation"]["experiment"]["impact"]["probe"] = "P9";
  EXPECT_EQ(error_path(d), "/validation/experiment/impact/probe");
  d = lobovsky;
  d["validation"]["experiment"]["impact"]["band"] = Json::array({3.5, 4.0});
  EXPECT_EQ(error_path(d), "/validation/experiment/impact/band");
  d = lobovsky;
  d["validation"]["experiment"]["front"]["x_star"] = Json::array({0.1, 0.2});
  EXPECT_EQ(error_path(d), "/validation/experiment/front/x_star");
  d = lobovsky;
  d["validation"]["experiment"]["gate"] = 1.0;
  EXPECT_EQ(error_path(d), "/validation/experiment/gate");
  d = minimal_case();
  d["fill"]["lattice"] = "squeezed";
  EXPECT_EQ(error_path(d), "/fill/lattice");
}

}  // namespace sloshsph
