#include "sloshsph/validation.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "sloshsph/eos.hpp"
#include "sloshsph/output_file.hpp"
#include "sloshsph/scene.hpp"

namespace sloshsph {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream s(line);
  for (std::string cell; std::getline(s, cell, ',');) cells.push_back(cell);
  return cells;
}

std::vector<std::string> read_header(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  if (!std::getline(in, line)) return {};
  return split_csv_line(line);
}

// Reads the named columns of a CSV written by the analyzers.
std::vector<std::vector<double>> read_columns(const std::filesystem::path& file,
                                              const std::vector<std::string>& names) {
  std::ifstream in(file);
  std::string line;
  std::vector<std::vector<double>> columns(names.size());
  if (!std::getline(in, line)) return columns;
  const std::vector<std::string> header = split_csv_line(line);
  std::vector<int> index(names.size(), -1);
  for (std::size_t n = 0; n < names.size(); ++n) {
    for (std::size_t h = 0; h < header.size(); ++h) {
      if (header[h] == names[n]) index[n] = static_cast<int>(h);
    }
  }
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = split_csv_line(line);
    for (std::size_t n = 0; n < names.size(); ++n) {
      if (index[n] >= 0 && static_cast<std::size_t>(index[n]) < cells.size()) {
        columns[n].push_back(std::stod(cells[static_cast<std::size_t>(index[n])]));
      }
    }
  }
  return columns;
}

// ln|e^x - 1| without overflow for large |x| or cancellation for small.
double log_abs_expm1(double x) {
  if (std::abs(x) < 1.0) return std::log(std::abs(std::expm1(x)));
  return x > 0.0 ? x + std::log1p(-std::exp(-x)) : std::log1p(-std::exp(x));
}

std::string format(const char* pattern, double a, double b = 0.0, double c = 0.0) {
  char text[256];
  std::snprintf(text, sizeof text, pattern, a, b, c);
  return text;
}

template <int Dim>
double total_mass(const ParticleSet<Dim>& fluid) {
  double m = 0.0;
  for (const double x : fluid.mass) m += x;
  return m;
}

}  // namespace

double oscillation_period(const std::vector<double>& t, const std::vector<double>& x) {
  if (t.size() < 4) return kNaN;
  double mean = 0.0;
  for (const double v : x) mean += v;
  mean /= static_cast<double>(x.size());
  std::vector<double> crossings;
  for (std::size_t i = 1; i < x.size(); ++i) {
    const double a = x[i - 1] - mean, b = x[i] - mean;
    if ((a < 0.0 && b >= 0.0) || (a > 0.0 && b <= 0.0)) {
      crossings.push_back(t[i - 1] + (t[i] - t[i - 1]) * a / (a - b));
    }
  }
  if (crossings.size() < 3) return kNaN;
  // Consecutive mean-crossings are half a period apart.
  return 2.0 * (crossings.back() - crossings.front()) / static_cast<double>(crossings.size() - 1);
}

DampedOscillation fit_damped_oscillation(const std::vector<double>& t, const std::vector<double>& x,
                                         double t_start) {
  DampedOscillation out{kNaN, kNaN, kNaN, kNaN};
  std::vector<double> s, y;
  for (std::size_t i = 0; i < std::min(t.size(), x.size()); ++i) {
    if (t[i] >= t_start) s.push_back(t[i] - t_start), y.push_back(x[i]);
  }
  const double start_period = oscillation_period(s, y);
  if (s.size() < 8 || !(start_period > 0.0)) return out;
  Eigen::Vector3d coefficients = Eigen::Vector3d::Zero();
  // The residual of the best linear coefficients for one (omega, gamma).
  auto residual = [&](double omega, double gamma) {
    Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
    Eigen::Vector3d right = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < s.size(); ++i) {
      const double e = std::exp(-gamma * s[i]);
      const Eigen::Vector3d basis(1.0, e * std::cos(omega * s[i]), e * std::sin(omega * s[i]));
      normal += basis * basis.transpose();
      right += basis * y[i];
    }
    coefficients = normal.ldlt().solve(right);
    double sum = 0.0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const double e = std::exp(-gamma * s[i]);
      const double fit = coefficients[0] + e * (coefficients[1] * std::cos(omega * s[i]) +
                                                coefficients[2] * std::sin(omega * s[i]));
      sum += (y[i] - fit) * (y[i] - fit);
    }
    return sum;
  };
  const double omega0 = 2.0 * std::numbers::pi / start_period;
  double omega = omega0, gamma = 0.0, step = 0.02 * omega0;
  double best = residual(omega, gamma);
  while (step > 1e-10 * omega0) {
    bool moved = false;
    for (const auto& [d_omega, d_gamma] :
         {std::pair{step, 0.0}, {-step, 0.0}, {0.0, step}, {0.0, -step}}) {
      const double trial = residual(omega + d_omega, gamma + d_gamma);
      if (trial < best) {
        best = trial, omega += d_omega, gamma += d_gamma, moved = true;
        break;
      }
    }
    if (!moved) step *= 0.5;
  }
  residual(omega, gamma);
  out.period = 2.0 * std::numbers::pi / omega;
  out.rate = gamma;
  out.amplitude = std::hypot(coefficients[1], coefficients[2]);
  out.rms = std::sqrt(best / static_cast<double>(s.size()));
  return out;
}

double order_from_errors(double e1, double e2, double h1, double h2) {
  return e1 > 0.0 && e2 > 0.0 ? std::log(e1 / e2) / std::log(h1 / h2) : kNaN;
}

double observed_order(double f1, double f2, double f3, double h1, double h2, double h3) {
  const double ratio = (f1 - f2) / (f2 - f3);
  if (!(ratio > 0.0) || !std::isfinite(ratio) || !(h1 > h2 && h2 > h3 && h3 > 0.0)) return kNaN;
  const double a1 = std::log(h1 / h2), a2 = std::log(h2 / h3), target = std::log(ratio);
  // ln of the right side: p a2 + ln((e^(p a1) - 1) / (e^(p a2) - 1)), ln(a1 / a2) at p = 0.
  auto excess = [&](double p) {
    const double model =
        p == 0.0 ? std::log(a1 / a2) : p * a2 + log_abs_expm1(p * a1) - log_abs_expm1(p * a2);
    return model - target;
  };
  double low = -1.0, high = 1.0;
  while (excess(low) > 0.0) {
    high = low;
    low *= 2.0;
    if (low < -1e6) return kNaN;
  }
  while (excess(high) < 0.0) {
    low = high;
    high *= 2.0;
    if (high > 1e6) return kNaN;
  }
  for (int i = 0; i < 200 && high - low > 1e-13 * std::max(1.0, std::abs(low)); ++i) {
    const double mid = 0.5 * (low + high);
    (excess(mid) < 0.0 ? low : high) = mid;
  }
  return 0.5 * (low + high);
}

std::vector<ColumnPeak> column_peaks(const std::filesystem::path& csv) {
  std::vector<std::string> names = read_header(csv);
  if (names.empty()) throw std::runtime_error(csv.string() + ": missing or empty");
  if (names.front() != "t") {
    throw std::runtime_error(csv.string() + ": expected a header starting with t");
  }
  const auto columns = read_columns(csv, names);
  std::vector<ColumnPeak> peaks;
  if (columns.front().empty()) return peaks;
  for (std::size_t c = 1; c < names.size(); ++c) {
    ColumnPeak peak{names[c], -1.0, 0.0};
    for (std::size_t row = 0; row < columns[c].size(); ++row) {
      if (std::abs(columns[c][row]) > peak.peak) {
        peak.peak = std::abs(columns[c][row]);
        peak.time = columns[0][row];
      }
    }
    peaks.push_back(peak);
  }
  return peaks;
}

double sloshing_period_reference(double gravity, double length, double depth, double sound_speed) {
  const double k = std::numbers::pi / length;
  double omega = std::sqrt(gravity * k * std::tanh(k * depth));
  if (sound_speed > 0.0) {
    // Fixed point of omega = sqrt(g m tanh(m h)), m = sqrt(k^2 - omega^2 / c0^2): a
    // contraction while omega / c0 << k (the gravity wave is far slower than sound).
    for (int iteration = 0; iteration < 200; ++iteration) {
      const double m2 = k * k - omega * omega / (sound_speed * sound_speed);
      if (m2 <= 0.0) return std::numeric_limits<double>::quiet_NaN();
      const double m = std::sqrt(m2);
      const double next = std::sqrt(gravity * m * std::tanh(m * depth));
      const bool converged = std::abs(next - omega) <= 1e-15 * omega;
      omega = next;
      if (converged) break;
    }
  }
  return 2.0 * std::numbers::pi / omega;
}

double poiseuille_velocity(double y, double t, double force, double nu, double d) {
  const double pi = std::numbers::pi;
  double u = force / (2.0 * nu) * y * (d - y);
  const double amplitude = 4.0 * force * d * d / (nu * pi * pi * pi);
  for (int n = 0; n < 100000; ++n) {
    const double k = 2.0 * n + 1.0;
    const double term = amplitude / (k * k * k) * std::sin(k * pi * y / d) *
                        std::exp(-k * k * pi * pi * nu * t / (d * d));
    u -= term;
    // The bound on the rest of the series (terms fall at least as 1/k^3) is below round-off.
    if (amplitude / (k * k * k) * std::exp(-k * k * pi * pi * nu * t / (d * d)) <
        1e-16 * std::abs(u) + 1e-300)
      break;
  }
  return u;
}

std::vector<PoiseuilleBin> poiseuille_profile(const ParticleSet<2>& fluid, double y0, double d,
                                              int bins, double t, double force, double nu) {
  std::vector<PoiseuilleBin> out(static_cast<std::size_t>(std::max(bins, 1)));
  for (std::size_t i = 0; i < fluid.size(); ++i) {
    const double y = fluid.position[i].y() - y0;
    const long b = static_cast<long>(std::floor(y / d * static_cast<double>(out.size())));
    if (b < 0 || b >= static_cast<long>(out.size())) continue;
    PoiseuilleBin& bin = out[static_cast<std::size_t>(b)];
    bin.y += y;
    bin.velocity += fluid.velocity[i].x();
    bin.reference += poiseuille_velocity(y, t, force, nu, d);
    ++bin.count;
  }
  for (auto& bin : out) {
    if (bin.count == 0) continue;
    const double n = static_cast<double>(bin.count);
    bin.y = bin.y / n + y0;
    bin.velocity /= n;
    bin.reference /= n;
  }
  return out;
}

double poiseuille_error(const std::vector<PoiseuilleBin>& bins) {
  double error2 = 0.0, reference2 = 0.0;
  for (const auto& bin : bins) {
    if (bin.count == 0) continue;
    error2 += (bin.velocity - bin.reference) * (bin.velocity - bin.reference);
    reference2 += bin.reference * bin.reference;
  }
  return reference2 > 0.0 ? std::sqrt(error2 / reference2) : kNaN;
}

double taylor_green_decay_rate(double nu, double length) {
  return 16.0 * std::numbers::pi * std::numbers::pi * nu / (length * length);
}

TaylorGreenDecay taylor_green_decay(const std::vector<double>& t,
                                    const std::vector<double>& kinetic, double rate) {
  TaylorGreenDecay out{kNaN, kNaN, kNaN};
  const std::size_t n = std::min(t.size(), kinetic.size());
  if (n < 2 || !(kinetic[0] > 0.0)) return out;
  const double lost = -std::expm1(-rate * (t[n - 1] - t[0]));
  if (!(lost > 0.0)) return out;
  double worst = 0.0, sum2 = 0.0;
  double st = 0.0, sl = 0.0, stt = 0.0, stl = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(kinetic[i] > 0.0)) return out;
    const double dt = t[i] - t[0];
    const double deviation = std::abs(kinetic[i] / kinetic[0] - std::exp(-rate * dt)) / lost;
    worst = std::max(worst, deviation);
    if (i > 0) sum2 += deviation * deviation;
    const double l = std::log(kinetic[i] / kinetic[0]);
    st += dt, sl += l, stt += dt * dt, stl += dt * l;
  }
  const double m = static_cast<double>(n);
  out.error = worst;
  out.rms = std::sqrt(sum2 / (m - 1.0));
  out.fitted_rate = -(m * stl - st * sl) / (m * stt - st * st);
  return out;
}

template <int Dim>
std::size_t particles_outside(const TankGeometryOf<Dim>& geometry, const ParticleSet<Dim>& fluid) {
  std::size_t lost = 0;
  for (const auto& p : fluid.position) lost += geometry.inside(p) ? 0 : 1;
  return lost;
}
template std::size_t particles_outside<2>(const TankGeometry&, const ParticleSet<2>&);
template std::size_t particles_outside<3>(const TankGeometry3&, const ParticleSet<3>&);

Point2 centroid(const ParticleSet<2>& fluid) {
  Point2 moment = Point2::Zero();
  for (std::size_t i = 0; i < fluid.size(); ++i) moment += fluid.mass[i] * fluid.position[i];
  return moment / total_mass(fluid);
}

Json two_d_section_of(const Json& three_d_case) {
  Json d = three_d_case;
  const Json box = three_d_case.value("geometry", Json::object());
  Json geometry = {{"type", "wing_tank"}};
  // The 2-D wing tank's keys for the box's, where the 3-D case gives them.
  for (const auto& [key3, key2] : std::vector<std::pair<std::string, std::string>>{
           {"span", "length"},
           {"root_height", "root_height"},
           {"tip_height", "tip_height"},
           {"rib_count", "rib_count"},
           {"slot_fraction", "gap_fraction"},
           {"ribs_with_holes", "ribs_with_holes"},
           {"hole_height_fraction", "hole_fraction"}}) {
    if (box.contains(key3)) geometry[key2] = box[key3];
  }
  d["dimension"] = 2;
  d["name"] = three_d_case.value("name", std::string("case")) + "_2d";
  d["geometry"] = geometry;
  d.erase("validation");
  return d;
}

ValidationOutcome compare_peak_loads(const Json& summary_3d, const Json& summary_2d) {
  ValidationOutcome out;
  out.error = kNaN;
  const Json& peaks2 = summary_2d.value("peak_skin_pressure", Json::object());
  const Json& peaks3 = summary_3d.value("peak_skin_pressure", Json::object());
  double largest = 0.0;
  for (const auto& [name, peak] : peaks2.items())
    largest = std::max(largest, std::abs(peak["peak_pressure_pa"].get<double>()));
  if (!(largest > 0.0) || peaks3.empty()) {
    out.detail = "no skin pressures to compare";
    return out;
  }
  double worst = 0.0;
  std::string worst_skin;
  int compared = 0;
  for (const auto& [name, peak] : peaks2.items()) {
    const double p2 = peak["peak_pressure_pa"].get<double>();
    // A skin the fuel presses on: a suction peak (the fluid's tension, a few per cent of the
    // loads) is the particles' noise, not a load.
    if (p2 < 0.02 * largest || !peaks3.contains(name)) continue;
    const double p3 = peaks3[name]["peak_pressure_pa"].get<double>();
    const double difference = std::abs(p3 - p2) / std::abs(p2);
    if (difference >= worst) worst = difference, worst_skin = name;
    ++compared;
  }
  out.error = compared > 0 ? worst : kNaN;
  out.detail = format(
                   "largest |P3 - P2| / P2 of the 25 ms peak skin pressures over %g skins "
                   "pressed to 2 %% of the largest (%.4g at ",
                   compared, worst) +
               worst_skin + ") against the same case as the 2-D section";
  return out;
}

namespace {
// x(t) from samples (ts, xs) by linear interpolation; NaN outside them.
double interpolate_at(const std::vector<double>& ts, const std::vector<double>& xs, double t) {
  if (ts.size() < 2 || t < ts.front() || t > ts.back()) return kNaN;
  const auto upper = std::lower_bound(ts.begin(), ts.end(), t);
  const std::size_t j = std::max<std::size_t>(1, static_cast<std::size_t>(upper - ts.begin()));
  const double w = (t - ts[j - 1]) / (ts[j] - ts[j - 1]);
  return xs[j - 1] + w * (xs[j] - xs[j - 1]);
}
}  // namespace

GaugeComparison compare_gauges(const GaugeExperimentSpec& e, const std::vector<double>& run_t,
                               const std::vector<std::vector<double>>& run_heights,
                               const std::vector<double>& probe_t,
                               const std::vector<double>& probe_p) {
  GaugeComparison out;
  for (std::size_t g = 0; g < e.heights.size(); ++g) {
    double squares = 0.0;
    std::size_t n = 0;
    for (std::size_t k = 0; k < e.t.size(); ++k) {
      const double h = interpolate_at(run_t, run_heights[g], e.t[k]);
      if (std::isnan(h)) continue;
      squares += (h - e.heights[g].second[k]) * (h - e.heights[g].second[k]);
      ++n;
    }
    out.times = std::max(out.times, n);
    // No sample at all (a run that stopped at once) is a failure, not a zero error.
    const double rms = n > 0 ? std::sqrt(squares / n) / e.length_scale : kNaN;
    out.rms.emplace_back(e.heights[g].first, rms);
    out.error = std::isnan(rms) ? rms : std::max(out.error, rms);
  }
  if (!e.mean_probe.empty()) {
    double sum = 0.0;
    std::size_t n = 0;
    for (std::size_t k = 0; k < probe_t.size(); ++k) {
      if (probe_t[k] < e.mean_window[0] || probe_t[k] > e.mean_window[1]) continue;
      sum += probe_p[k];
      ++n;
    }
    out.run_mean = n > 0 ? sum / n : kNaN;
    out.mean_error = std::abs(out.run_mean - e.mean_pressure) / e.mean_pressure;
    out.error = std::isnan(out.mean_error) || std::isnan(out.error)
                    ? kNaN
                    : std::max(out.error, out.mean_error);
  }
  return out;
}

ExperimentComparison compare_with_experiment(const ExperimentSpec& e, double rho0, double gravity,
                                             const std::vector<double>& front_t,
                                             const std::vector<double>& front_x,
                                             const std::vector<double>& probe_t,
                                             const std::vector<double>& probe_p) {
  ExperimentComparison out;
  const double H = e.length_scale;
  const double time_scale = std::sqrt(H / gravity);  // t* = t / time_scale
  // The run's front at each measured time, linearly interpolated between samples.
  double worst = 0.0;
  for (std::size_t k = 0; k < e.front_t.size(); ++k) {
    const double x = interpolate_at(front_t, front_x, e.front_t[k] * time_scale);
    if (std::isnan(x)) continue;
    worst = std::max(worst, std::abs((x - e.origin_x) / H - e.front_x[k]));
    ++out.front_points;
  }
  out.front_error = out.front_points > 0 ? worst / std::abs(e.front_x.back()) : kNaN;
  // The first impact: the largest reading inside the window.
  const double pressure_scale = rho0 * gravity * H;
  out.peak = kNaN;
  for (std::size_t k = 0; k < probe_t.size(); ++k) {
    const double t_star = probe_t[k] / time_scale;
    if (t_star < e.impact_window[0] || t_star > e.impact_window[1]) continue;
    const double p_star = probe_p[k] / pressure_scale;
    if (!(p_star <= out.peak)) {
      out.peak = p_star;
      out.peak_time = t_star;
    }
  }
  out.peak_error = std::abs(out.peak - e.impact_median) / e.impact_median;
  out.peak_in_band = out.peak >= e.impact_low && out.peak <= e.impact_high;
  return out;
}

namespace {

// What every metric reports besides its error: lost particles, energy.
template <int Dim>
ValidationOutcome outcome_basics(const BasicTankRun<Dim>& run, const Json& summary) {
  ValidationOutcome out;
  out.particles_lost = particles_outside<Dim>(run.geometry(), run.state().fluid);
  if (summary.contains("energy")) {
    out.max_kinetic = summary["energy"]["max_kinetic_j"].get<double>();
    out.energy_change = summary["energy"]["total_change_j"].get<double>();
  }
  out.error = kNaN;
  return out;
}

// hydrostatic_profile: the interior bins against the Tait fluid's exact hydrostatic pressure.
template <int Dim>
void profile_outcome(const BasicTankRun<Dim>& run, ValidationOutcome& out) {
  const CaseSpec& spec = run.spec();
  const auto bins = pressure_profile<Dim>(run.geometry(), run.state().fluid, spec.model.rho0,
                                          spec.gravity, spec.model.h, 10, run.state().sound_speed);
  double worst = 0.0;
  int used = 0;
  for (const auto& b : bins) {
    if (b.count == 0) continue;
    worst = std::max(worst, std::abs(b.pressure - b.hydrostatic) / b.hydrostatic);
    ++used;
  }
  out.error = used > 0 ? worst : kNaN;
  out.detail = format(
      "largest |P - P_Tait(H - y)| / P_Tait over %g interior bins (the compressible fluid's "
      "exact hydrostatic pressure)",
      used);
}

// full_compartment: the analytic check's error, only while the compartment is full.
void full_compartment_outcome(const Json& summary, ValidationOutcome& out) {
  const Json& check = summary.value("analytic_check", Json::object());
  if (check.value("compartment_full", false)) {
    out.error = check["relative_l2_error"].get<double>();
    out.detail = "relative L2 error of (P_L - P_U) against m_c a_n / w (A in 3-D) over the gust";
  } else if (check.contains("compartment_fill")) {
    // The reference holds for a full compartment only: no error to judge.
    out.detail = format("compartment not full (fill %.4f): m_c a_n / w does not apply",
                        check["compartment_fill"].get<double>());
  }
}

// The stress cases' figure: the largest compression.
template <int Dim>
void stability_outcome(const BasicTankRun<Dim>& run, ValidationOutcome& out) {
  out.error = run.state().max_compression;
  out.detail = "largest |rho / rho0 - 1|";
}

}  // namespace

namespace {
// metric gauge_experiment, in 2-D and 3-D: gauges.csv (and probes.csv) against the experiment.
void gauge_experiment_outcome(const CaseSpec& spec, const std::filesystem::path& directory,
                              ValidationOutcome& out) {
  const GaugeExperimentSpec& e = spec.validation.gauge_experiment;
  std::vector<std::string> names = {"t"};
  for (const auto& [name, heights] : e.heights) names.push_back(name);
  auto columns = read_columns(directory / "gauges.csv", names);
  const std::vector<double> run_t = std::move(columns[0]);
  columns.erase(columns.begin());
  std::vector<std::vector<double>> probe(2);
  if (!e.mean_probe.empty()) probe = read_columns(directory / "probes.csv", {"t", e.mean_probe});
  const GaugeComparison c = compare_gauges(e, run_t, columns, probe[0], probe[1]);
  out.error = c.error;
  out.detail = format("RMS |h - h_exp| / %.3g m over %g measured times:", e.length_scale,
                      static_cast<double>(c.times));
  for (const auto& [name, rms] : c.rms) out.detail += " " + name + format(" %.4f", rms);
  if (!e.mean_probe.empty()) {
    out.detail +=
        "; " + e.mean_probe +
        format(" mean over %.2f to %.2f s", e.mean_window[0], e.mean_window[1]) +
        format(" %.0f Pa against %.0f Pa (%.4f)", c.run_mean, e.mean_pressure, c.mean_error);
  }
}
}  // namespace

ValidationOutcome evaluate_validation(const std::string& metric, const TankRun3& run,
                                      const std::filesystem::path& directory) {
  const Json summary = run.summary();
  ValidationOutcome out = outcome_basics(run, summary);
  if (metric == "hydrostatic_profile") {
    profile_outcome(run, out);
  } else if (metric == "full_compartment") {
    full_compartment_outcome(summary, out);
  } else if (metric == "gauge_experiment") {
    gauge_experiment_outcome(run.spec(), directory, out);
  } else if (metric == "stability") {
    stability_outcome(run, out);
  } else {
    out.detail = "metric " + metric + " is not available in 3-D";
  }
  return out;
}

ValidationOutcome evaluate_validation(const std::string& metric, const Point2& initial_centroid,
                                      const TankRun& run, const std::filesystem::path& directory) {
  const CaseSpec& spec = run.spec();
  const auto& fluid = run.state().fluid;
  const Json summary = run.summary();
  ValidationOutcome out = outcome_basics(run, summary);
  const double rho0 = spec.model.rho0, g = spec.gravity;
  Point2 lower, upper;
  spec.geometry.bounds(lower, upper);
  const double width = upper.x() - lower.x();
  const double depth = total_mass(fluid) / rho0 / width;

  // The lowest sloshing mode of the compressible fluid holding the run's mass, at its still
  // depth (the rows compressed by the weight above them): c0, that depth and the period.
  auto lowest_mode = [&] {
    const double c0 = run.state().sound_speed;
    const double still_depth = compressed_depth(TaitEos{rho0, c0}, g, depth);
    return std::tuple{c0, still_depth, sloshing_period_reference(g, width, still_depth, c0)};
  };
  if (metric == "hydrostatic_profile" || metric == "still_water") {
    profile_outcome(run, out);
    if (metric == "still_water") {
      // Bottom pressure from the last skin-pressure sample against rho g H.
      const auto columns = read_columns(directory / "pressures.csv", {"C01_L"});
      if (!columns[0].empty()) {
        const double expected = rho0 * g * depth;
        const double bottom = columns[0].back();
        const double deviation = std::abs(bottom - expected) / expected;
        out.detail += format("; bottom pressure %.1f Pa vs rho g H = %.1f Pa (%.4f)", bottom,
                             expected, deviation);
        out.error = std::max(out.error, deviation);
      }
    }
  } else if (metric == "full_compartment") {
    full_compartment_outcome(summary, out);
  } else if (metric == "sloshing_period") {
    // The period of a damped cosine fitted from a quarter period on (as sloshing_damping): the
    // count of mean crossings is biased when the amplitude decays over the record.
    const auto columns = read_columns(directory / "cog.csv", {"t", "x"});
    const auto [c0, still_depth, reference] = lowest_mode();
    const double period = fit_damped_oscillation(columns[0], columns[1], 0.25 * reference).period;
    // The incompressible fluid's for comparison.
    const double incompressible = sloshing_period_reference(g, width, depth);
    out.error = std::abs(period - reference) / reference;
    out.detail = format(
        "fitted period %.5f s vs %.5f s from omega^2 = g m tanh(m h), m^2 = k^2 - omega^2 / c0^2, "
        "h = %.5f m",
        period, reference, still_depth);
    out.detail +=
        format(" (c0 %.4g m/s; incompressible, h = mass / (rho0 L): %.5f s, %.3f %% shorter)", c0,
               incompressible, 100.0 * (1.0 - incompressible / reference));
  } else if (metric == "sloshing_damping") {
    // Linear theory (Lamb 1932, art. 348): the free-slip walls and bottom leave the potential
    // mode's own dissipation, amplitude decay 2 nu k^2. The start-up transient (the fill's
    // per-column hydrostatic pressure is not the mode's) is over well within a quarter period.
    const auto columns = read_columns(directory / "cog.csv", {"t", "x"});
    const double reference_period = std::get<2>(lowest_mode());
    const DampedOscillation fit =
        fit_damped_oscillation(columns[0], columns[1], 0.25 * reference_period);
    const double k = std::numbers::pi / width;
    const double nu = spec.model.mu / rho0;
    const double reference = 2.0 * nu * k * k;
    const double omega = 2.0 * std::numbers::pi / reference_period;
    if (spec.model.no_slip) {
      out.detail = "no-slip walls: the free-slip decay 2 nu k^2 does not apply";
    } else {
      // The damping ratio's error: the reference rate is all but zero for water.
      out.error = std::abs(fit.rate - reference) / omega;
      out.detail = format("fitted decay %.4g 1/s (damping ratio %.4g) vs 2 nu k^2 = %.3g 1/s; ",
                          fit.rate, fit.rate / omega, reference);
      out.detail += format("fitted period %.5f s vs %.5f s; fit residual %.2g of the amplitude",
                           fit.period, reference_period, fit.rms / fit.amplitude);
    }
  } else if (metric == "free_fall") {
    const auto columns = read_columns(directory / "cog.csv", {"t", "y"});
    double worst = 0.0, scale = 0.0;
    for (std::size_t i = 0; i < columns[0].size(); ++i) {
      const double t = columns[0][i];
      const double reference = initial_centroid.y() - 0.5 * g * t * t;
      worst = std::max(worst, std::abs(columns[1][i] - reference));
      scale = std::max(scale, 0.5 * g * t * t);
    }
    out.error = scale > 0.0 ? worst / scale : kNaN;
    out.detail = format("largest |y_c - (y0 - g t^2 / 2)| / (g t_end^2 / 2), drop %.3f m", scale);
  } else if (metric == "poiseuille") {
    // From rest under the last phase's body force along x for the whole run (the phases'
    // durations added up: the phase clock restarts at each phase).
    double t = 0.0;
    for (const auto& phase : spec.phases) t += phase.duration;
    const PhaseSpec& last = spec.phases.back();
    const double force = phase_body_force(spec, last).at(last.duration).x();
    const double nu = spec.model.mu / rho0;
    const double d = upper.y() - lower.y();
    // One bin per lattice row.
    const int bins = std::max(1, static_cast<int>(std::lround(d / spec.model.dx)));
    const auto profile = poiseuille_profile(fluid, lower.y(), d, bins, t, force, nu);
    out.error = nu > 0.0 ? poiseuille_error(profile) : kNaN;
    std::ostringstream csv;
    csv << "y,particles,u,u_reference\n";
    csv.precision(10);
    for (const auto& b : profile) {
      if (b.count > 0)
        csv << b.y << ',' << b.count << ',' << b.velocity << ',' << b.reference << '\n';
    }
    write_file_atomically(directory / "poiseuille.csv", csv.str());
    const double centre = poiseuille_velocity(0.5 * d, t, force, nu, d);
    out.detail = format(
        "relative L2 of u_x in rows across the plates against the start-up series "
        "(Morris et al. 1997) at t = %.3f s; u_centre = %.4g m/s, Re = %.3g",
        t, centre, centre * d / nu);
  } else if (metric == "dam_break_experiment") {
    const ExperimentSpec& e = spec.validation.experiment;
    const auto front = read_columns(directory / "front.csv", {"t", "front_x"});
    const auto probe = read_columns(directory / "probes.csv", {"t", e.impact_probe});
    const ExperimentComparison c =
        compare_with_experiment(e, rho0, g, front[0], front[1], probe[0], probe[1]);
    // Both must hold: the worse of the front's and the impact peak's relative errors (NaN,
    // and so a failure, when either could not be measured: std::max would drop a NaN).
    out.error = std::isfinite(c.front_error) && std::isfinite(c.peak_error)
                    ? std::max(c.front_error, c.peak_error)
                    : kNaN;
    out.detail = format("surge front: largest |X - X_exp| / X_end %.4f over %g measured times; ",
                        c.front_error, static_cast<double>(c.front_points));
    out.detail += "first impact at " + e.impact_probe +
                  format(": P* = %.3f at t* = %.3f", c.peak, c.peak_time);
    out.detail += format(" against the median %.3f (band %.3g to %.3g, ", e.impact_median,
                         e.impact_low, e.impact_high);
    out.detail += c.peak_in_band ? "inside)" : "outside)";
  } else if (metric == "gauge_experiment") {
    gauge_experiment_outcome(spec, directory, out);
  } else if (metric == "taylor_green") {
    // energy.csv's t is the phase time: each phase's samples start at the durations before it.
    std::vector<double> t, kinetic;
    std::ifstream in(directory / "energy.csv");
    std::string line;
    std::getline(in, line);  // phase,t,kinetic,potential
    while (std::getline(in, line)) {
      const std::vector<std::string> cells = split_csv_line(line);
      if (cells.size() < 3) continue;
      double start = 0.0;
      for (const auto& phase : spec.phases) {
        if (phase.name == cells[0]) break;
        start += phase.duration;
      }
      t.push_back(start + std::stod(cells[1]));
      kinetic.push_back(std::stod(cells[2]));
    }
    const double nu = spec.model.mu / rho0, length = upper.x() - lower.x();
    const double rate = taylor_green_decay_rate(nu, length);
    const TaylorGreenDecay decay = taylor_green_decay(t, kinetic, rate);
    out.error = decay.error;
    std::ostringstream csv;
    csv << "t,kinetic_ratio,reference\n";
    csv.precision(10);
    for (std::size_t i = 0; i < t.size(); ++i) {
      csv << t[i] << ',' << kinetic[i] / kinetic[0] << ',' << std::exp(-rate * (t[i] - t[0]))
          << '\n';
    }
    write_file_atomically(directory / "taylor_green.csv", csv.str());
    const double amplitude = spec.fill.taylor_green ? spec.fill.taylor_green->amplitude : 0.0;
    out.detail =
        format(
            "largest |E/E0 - exp(-16 pi^2 nu t / L^2)| / (1 - exp(-16 pi^2 nu t_end / L^2)) "
            "over energy.csv (Taylor & Green 1937), Re = U L / nu = %.4g; RMS %.4g",
            amplitude * length / nu, decay.rms) +
        format(", fitted decay rate %.5g 1/s vs %.5g 1/s", decay.fitted_rate, rate);
  } else {
    stability_outcome(run, out);
  }
  return out;
}

std::vector<SchemeResult> best_per_metric(const std::vector<SchemeResult>& results) {
  std::vector<std::string> metrics;
  for (const SchemeResult& r : results) {
    if (std::find(metrics.begin(), metrics.end(), r.metric) == metrics.end())
      metrics.push_back(r.metric);
  }
  std::vector<SchemeResult> best;
  for (const std::string& metric : metrics) {
    std::vector<SchemeResult> runs;
    for (const SchemeResult& r : results) {
      if (r.metric == metric && std::isfinite(r.error) && r.wall_seconds >= 0.0) runs.push_back(r);
    }
    // Each case's longest run, then their median: the budget.
    std::vector<std::pair<std::string, double>> longest;
    for (const SchemeResult& r : runs) {
      auto it = std::find_if(longest.begin(), longest.end(),
                             [&](const auto& l) { return l.first == r.name; });
      if (it == longest.end()) {
        longest.emplace_back(r.name, r.wall_seconds);
      } else {
        it->second = std::max(it->second, r.wall_seconds);
      }
    }
    if (longest.empty()) continue;
    std::vector<double> walls;
    for (const auto& l : longest) walls.push_back(l.second);
    std::sort(walls.begin(), walls.end());
    const double budget = walls[(walls.size() - 1) / 2];
    const SchemeResult* winner = nullptr;
    for (const SchemeResult& r : runs) {
      if (r.wall_seconds <= budget && (!winner || r.error < winner->error)) winner = &r;
    }
    if (winner) best.push_back(*winner);
  }
  return best;
}

}  // namespace sloshsph
