#pragma once
// Body force per unit mass in the tank frame: gravity minus the tank's own acceleration.
// The tank acceleration is data: one scalar signal of time per axis.
#include <array>
#include <cmath>
#include <memory>
#include <numbers>
#include <vector>

#include "sloshsph/types.hpp"

namespace sloshsph {

class Signal {
 public:
  virtual ~Signal() = default;
  virtual double value(double t) const = 0;
};

class ZeroSignal final : public Signal {
 public:
  double value(double) const override { return 0.0; }
};

// amplitude exp(-t / decay_time) sin(2 pi f t + phase)^exponent, zero before t = 0.
class DecayingSinusoid final : public Signal {
 public:
  DecayingSinusoid(double amplitude, double frequency, double decay_time, double phase,
                   int exponent)
      : amplitude_(amplitude),
        frequency_(frequency),
        decay_time_(decay_time),
        phase_(phase),
        exponent_(exponent) {}
  double value(double t) const override {
    if (t < 0.0) return 0.0;
    const double envelope = std::isinf(decay_time_) ? 1.0 : std::exp(-t / decay_time_);
    const double s = std::sin(2.0 * std::numbers::pi * frequency_ * t + phase_);
    return amplitude_ * envelope * (exponent_ == 2 ? s * s : s);
  }

 private:
  double amplitude_, frequency_, decay_time_, phase_;
  int exponent_;
};

// A constant from t = start on, reached over a linear ramp (ramp 0: a true step).
class StepSignal final : public Signal {
 public:
  StepSignal(double amplitude, double start, double ramp)
      : amplitude_(amplitude), start_(start), ramp_(ramp) {}
  double value(double t) const override {
    if (t < start_) return 0.0;
    if (ramp_ <= 0.0 || t >= start_ + ramp_) return amplitude_;
    return amplitude_ * (t - start_) / ramp_;
  }

 private:
  double amplitude_, start_, ramp_;
};

// Piecewise-linear table; constant beyond its ends.
class TableSignal final : public Signal {
 public:
  TableSignal(std::vector<double> times, std::vector<double> values)
      : times_(std::move(times)), values_(std::move(values)) {}
  double value(double t) const override;

 private:
  std::vector<double> times_, values_;
};

template <int Dim>
class BodyForce {
 public:
  BodyForce() { tank_acceleration_.fill(std::make_shared<ZeroSignal>()); }
  BodyForce(const Vec<Dim>& gravity,
            std::array<std::shared_ptr<const Signal>, Dim> tank_acceleration)
      : gravity_(gravity), tank_acceleration_(std::move(tank_acceleration)) {}

  const Vec<Dim>& gravity() const { return gravity_; }
  Vec<Dim> tank_acceleration(double t) const {
    Vec<Dim> a;
    for (int d = 0; d < Dim; ++d) a[d] = tank_acceleration_[d]->value(t);
    return a;
  }
  // The fluid is solved in the tank's frame, so it feels gravity minus the frame's acceleration.
  Vec<Dim> at(double t) const { return gravity_ - tank_acceleration(t); }

 private:
  Vec<Dim> gravity_ = Vec<Dim>::Zero();
  std::array<std::shared_ptr<const Signal>, Dim> tank_acceleration_;
};

}  // namespace sloshsph
