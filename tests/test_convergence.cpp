// Observed orders of convergence (with and without an exact reference) and the peaks of a
// history, as `sloshsph converge` and `validate` use them.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "sloshsph/validation.hpp"

namespace sloshsph {
namespace {

// f = f0 + C h^p at three spacings.
double observed(double f0, double c, double p, double h1, double h2, double h3) {
  auto f = [&](double h) { return f0 + c * std::pow(h, p); };
  return observed_order(f(h1), f(h2), f(h3), h1, h2, h3);
}

TEST(ObservedOrder, IsExactForAPowerLawAtAConstantRatio) {
  EXPECT_NEAR(observed(2.0, 3.0, 2.0, 0.04, 0.02, 0.01), 2.0, 1e-9);
  EXPECT_NEAR(observed(1e5, -4e6, 1.0, 0.03, 0.02, 0.02 / 1.5), 1.0, 1e-9);
  // Falling and rising sequences alike.
  EXPECT_NEAR(observed(-7.0, 0.5, 0.7, 0.9, 0.3, 0.1), 0.7, 1e-9);
  EXPECT_NEAR(observed(-7.0, -0.5, 0.7, 0.9, 0.3, 0.1), 0.7, 1e-9);
}

TEST(ObservedOrder, MatchesTheClosedFormAtAConstantRatio) {
  const double f1 = 1250.0, f2 = 1180.0, f3 = 1162.0, r = 1.5;
  EXPECT_NEAR(observed_order(f1, f2, f3, 0.045, 0.03, 0.02),
              std::log((f1 - f2) / (f2 - f3)) / std::log(r), 1e-9);
}

TEST(ObservedOrder, IsExactForAPowerLawAtOtherRatios) {
  EXPECT_NEAR(observed(1.0, -0.5, 1.5, 0.05, 0.03, 0.02), 1.5, 1e-9);
  EXPECT_NEAR(observed(10.0, 2.0, 2.0, 0.04, 0.03, 0.01), 2.0, 1e-9);
  EXPECT_NEAR(observed(10.0, 2.0, 4.0, 0.1, 0.09, 0.05), 4.0, 1e-8);
  // Differences that grow as the spacing shrinks: a negative order.
  EXPECT_NEAR(observed(0.0, 1.0, -0.5, 0.05, 0.03, 0.02), -0.5, 1e-9);
  // Near p = 0, where the model takes its limit.
  EXPECT_NEAR(observed(3.0, 1.0, 1e-3, 0.05, 0.03, 0.02), 1e-3, 1e-9);
}

TEST(ObservedOrder, IsNotANumberWhenTheSequenceIsNotMonotone) {
  EXPECT_TRUE(std::isnan(observed_order(1.0, 2.0, 1.5, 0.04, 0.02, 0.01)));
  EXPECT_TRUE(std::isnan(observed_order(2.0, 1.0, 1.5, 0.04, 0.02, 0.01)));
  EXPECT_TRUE(std::isnan(observed_order(1.0, 1.0, 1.5, 0.04, 0.02, 0.01)));
  EXPECT_TRUE(std::isnan(observed_order(1.0, 1.5, 1.5, 0.04, 0.02, 0.01)));
  EXPECT_TRUE(std::isnan(observed_order(1.0, std::nan(""), 1.5, 0.04, 0.02, 0.01)));
  // The spacings must decrease.
  EXPECT_TRUE(std::isnan(observed_order(3.0, 2.0, 1.5, 0.01, 0.02, 0.04)));
  EXPECT_TRUE(std::isnan(observed_order(3.0, 2.0, 1.5, 0.04, 0.04, 0.01)));
}

TEST(OrderFromErrors, IsTheSlopeOfTheErrorsOnLogAxes) {
  EXPECT_NEAR(order_from_errors(4e-2, 1e-2, 0.02, 0.01), 2.0, 1e-12);
  EXPECT_TRUE(std::isnan(order_from_errors(0.0, 1e-2, 0.02, 0.01)));
}

TEST(ColumnPeaks, GiveTheLargestMagnitudeOfEachColumnAndItsTime) {
  const auto file = std::filesystem::temp_directory_path() / "sloshsph_column_peaks.csv";
  std::ofstream(file) << "t,C01_U,C01_L\n0.025,-10,5\n0.05,-30,20\n0.075,25,-21\n";
  const auto peaks = column_peaks(file);
  ASSERT_EQ(peaks.size(), 2u);
  EXPECT_EQ(peaks[0].name, "C01_U");
  EXPECT_DOUBLE_EQ(peaks[0].peak, 30.0);
  EXPECT_DOUBLE_EQ(peaks[0].time, 0.05);
  EXPECT_EQ(peaks[1].name, "C01_L");
  EXPECT_DOUBLE_EQ(peaks[1].peak, 21.0);
  EXPECT_DOUBLE_EQ(peaks[1].time, 0.075);

  std::ofstream(file) << "t,C01_U,C01_L\n";
  EXPECT_TRUE(column_peaks(file).empty());
  std::ofstream(file) << "x,y\n1,2\n";
  EXPECT_THROW(column_peaks(file), std::runtime_error);
  std::filesystem::remove(file);
}

TEST(SchemeChoice, MostAccurateWithinTheMedianRunTimeWinsEachMetric) {
  const std::vector<SchemeResult> results = {
      // plain levels off; corrected converges; a third is accurate but slow.
      {"hydrostatic_profile", "plain", 0.016, 2.0},
      {"hydrostatic_profile", "plain", 0.014, 20.0},
      {"hydrostatic_profile", "corrected", 0.007, 8.0},
      {"hydrostatic_profile", "corrected", 0.003, 60.0},
      {"hydrostatic_profile", "slow", 0.001, 500.0},
      {"hydrostatic_profile", "nan", std::nan(""), 1.0},
      {"full_compartment", "lj", 0.016, 5.0},
      {"full_compartment", "adami", 0.004, 30.0},
  };
  const auto best = best_per_metric(results);
  ASSERT_EQ(best.size(), 2u);
  // Budget: the median of 20, 60 and 500 s is 60 s: "slow" is over it, "corrected" wins.
  EXPECT_EQ(best[0].metric, "hydrostatic_profile");
  EXPECT_EQ(best[0].name, "corrected");
  EXPECT_EQ(best[0].error, 0.003);
  // Two cases: the lower median (5 s) is the budget, so the cheap one wins.
  EXPECT_EQ(best[1].name, "lj");
  EXPECT_TRUE(best_per_metric({{"m", "only_nan", std::nan(""), 1.0}}).empty());
}

}  // namespace

// A run against a dam-break experiment: the front in the experiment's scaling, interpolated
// between the run's samples, and the first peak inside the window.
TEST(ExperimentComparison, FrontAndFirstImpactInTheExperimentsScaling) {
  ExperimentSpec e;
  e.length_scale = 0.3;
  e.origin_x = 0.6;
  e.front_t = {0.5, 1.0, 2.0};
  e.front_x = {0.4, 0.9, 2.4};
  e.impact_probe = "P1";
  e.impact_median = 3.0;
  e.impact_low = 2.5;
  e.impact_high = 4.5;
  e.impact_window = {2.2, 3.5};
  const double g = 9.81, rho0 = 1000.0, T = std::sqrt(0.3 / g), P = rho0 * g * 0.3;
  // A front exactly the experiment's at its times, linear between: no error.
  std::vector<double> t, x;
  for (double ts : {0.0, 0.5, 1.0, 2.0, 2.5}) t.push_back(ts * T);
  for (double xs : {0.0, 0.4, 0.9, 2.4, 3.0}) x.push_back(0.6 + 0.3 * xs);
  // Probe: a peak of 2 P* inside the window, a larger one after it (not the first impact).
  std::vector<double> pt = {2.0 * T, 2.4 * T, 2.5 * T, 3.0 * T, 3.6 * T};
  std::vector<double> pp = {0.0, 1.0 * P, 2.0 * P, 1.5 * P, 9.0 * P};
  ExperimentComparison c = compare_with_experiment(e, rho0, g, t, x, pt, pp);
  EXPECT_EQ(c.front_points, 3u);
  EXPECT_NEAR(c.front_error, 0.0, 1e-12);
  EXPECT_NEAR(c.peak, 2.0, 1e-12);
  EXPECT_NEAR(c.peak_time, 2.5, 1e-12);
  EXPECT_NEAR(c.peak_error, 1.0 / 3.0, 1e-12);
  EXPECT_FALSE(c.peak_in_band);
  // The front 0.12 H ahead everywhere: 0.12 / X_end; a measured time past the run is skipped.
  for (double& xi : x) xi += 0.12 * 0.3;
  e.front_t.push_back(3.0);
  e.front_x.push_back(3.0);
  c = compare_with_experiment(e, rho0, g, t, x, pt, pp);
  EXPECT_EQ(c.front_points, 3u);
  EXPECT_NEAR(c.front_error, 0.12 / 3.0, 1e-12);
  pp[2] = 3.3 * P;
  EXPECT_TRUE(compare_with_experiment(e, rho0, g, t, x, pt, pp).peak_in_band);
}

// The sloshing reference: incompressible linear theory, and the compressible fluid's root of
// omega^2 = g m tanh(m h), m^2 = k^2 - omega^2 / c0^2, which tends to it as c0 grows.
TEST(SloshingReference, CompressibleDispersionRelation) {
  const double g = 9.81, L = 1.0, h = 0.5, pi = std::numbers::pi;
  const double incompressible = sloshing_period_reference(g, L, h);
  EXPECT_NEAR(incompressible, 2.0 * pi / std::sqrt(g * pi * std::tanh(pi * h)), 1e-14);
  for (const double c0 : {15.0, 30.0, 1e4}) {
    const double period = sloshing_period_reference(g, L, h, c0);
    const double omega = 2.0 * pi / period;
    const double m = std::sqrt(pi * pi - omega * omega / (c0 * c0));
    EXPECT_NEAR(omega * omega, g * m * std::tanh(m * h), 1e-12) << c0;
    EXPECT_GT(period, incompressible) << c0;
  }
  // 0.41 % longer at 15 m/s; the change falls as 1 / c0^2.
  const double at15 = sloshing_period_reference(g, L, h, 15.0) / incompressible - 1.0;
  const double at30 = sloshing_period_reference(g, L, h, 30.0) / incompressible - 1.0;
  EXPECT_NEAR(at15, 0.00405, 0.00005);
  EXPECT_NEAR(at15 / at30, 4.0, 0.05);
}

// The damped-cosine fit behind the sloshing_damping and sloshing_period metrics: it recovers period
// and decay of a synthetic record from a quarter period on, with an offset and a start-up wiggle
// before it, and with a faster mode of 5 % of the amplitude on top (a higher sloshing mode) it
// misses the decay by 7 % (the bound: 10 %). A record that does not oscillate gives NaN.
TEST(DampedOscillationFit, RecoversPeriodAndDecay) {
  const double omega = 5.3, rate = 0.07, start = 0.3;
  std::vector<double> t, x, mixed;
  for (int i = 0; i <= 720; ++i) {
    const double s = 0.005 * i;
    t.push_back(s);
    const double mode = 0.5 + 0.008 * std::exp(-rate * s) * std::cos(omega * s + 0.4);
    x.push_back(s < start ? mode + 0.003 * std::sin(60.0 * s) : mode);
    mixed.push_back(x.back() + 0.0004 * std::cos(9.6 * s));
  }
  const DampedOscillation clean = fit_damped_oscillation(t, x, start);
  EXPECT_NEAR(clean.period, 2.0 * std::numbers::pi / omega, 1e-7);
  EXPECT_NEAR(clean.rate, rate, 1e-6);
  EXPECT_NEAR(clean.amplitude, 0.008 * std::exp(-rate * start), 1e-8);
  EXPECT_LT(clean.rms, 1e-9);
  const DampedOscillation noisy = fit_damped_oscillation(t, mixed, start);
  EXPECT_NEAR(noisy.period, 2.0 * std::numbers::pi / omega, 2e-3);
  EXPECT_NEAR(noisy.rate, rate, 0.1 * rate);
  const std::vector<double> flat(t.size(), 1.0);
  EXPECT_TRUE(std::isnan(fit_damped_oscillation(t, flat, start).period));
}

}  // namespace sloshsph
