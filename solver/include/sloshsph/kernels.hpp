#pragma once
// Smoothing kernels as small value types with compact support 2h. gradient(r_vec, r) returns
// grad_a W(r_a - r_b) for r_vec = r_a - r_b; factor(r) is (dW/dr) / r so that the gradient is
// factor * r_vec, which lets pair loops skip a division.
#include <numbers>
#include <variant>

#include "sloshsph/types.hpp"

namespace sloshsph {

template <int Dim>
struct CubicSplineKernel {
  static_assert(Dim == 2 || Dim == 3);
  double h;
  explicit CubicSplineKernel(double smoothing_length) : h(smoothing_length), sigma(norm(h)) {}
  double support() const { return 2.0 * h; }
  double value(double r) const {
    const double q = r / h;
    if (q >= 2.0) return 0.0;
    if (q >= 1.0) {
      const double t = 2.0 - q;
      return sigma * 0.25 * t * t * t;
    }
    return sigma * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
  }
  double factor(double r) const {
    const double q = r / h;
    if (q >= 2.0 || r <= 0.0) return 0.0;
    double dw_dq;
    if (q >= 1.0) {
      const double t = 2.0 - q;
      dw_dq = -0.75 * t * t;
    } else {
      dw_dq = -3.0 * q + 2.25 * q * q;
    }
    return sigma * dw_dq / (h * r);
  }
  Vec<Dim> gradient(const Vec<Dim>& r_vec, double r) const { return factor(r) * r_vec; }

 private:
  static double norm(double h) {
    if constexpr (Dim == 2) return 10.0 / (7.0 * std::numbers::pi * h * h);
    return 1.0 / (std::numbers::pi * h * h * h);
  }
  double sigma;
};

// Wendland C2 with support 2h: W = sigma (1 - q/2)^4 (2q + 1).
template <int Dim>
struct WendlandC2Kernel {
  static_assert(Dim == 2 || Dim == 3);
  double h;
  explicit WendlandC2Kernel(double smoothing_length) : h(smoothing_length), sigma(norm(h)) {}
  double support() const { return 2.0 * h; }
  double value(double r) const {
    const double q = r / h;
    if (q >= 2.0) return 0.0;
    const double t = 1.0 - 0.5 * q;
    const double t2 = t * t;
    return sigma * t2 * t2 * (2.0 * q + 1.0);
  }
  double factor(double r) const {
    const double q = r / h;
    if (q >= 2.0 || r <= 0.0) return 0.0;
    const double t = 1.0 - 0.5 * q;
    // dW/dq = -5 q (1 - q/2)^3, so (dW/dr)/r = -5 sigma t^3 / h^2.
    return -5.0 * sigma * t * t * t / (h * h);
  }
  Vec<Dim> gradient(const Vec<Dim>& r_vec, double r) const { return factor(r) * r_vec; }

 private:
  static double norm(double h) {
    if constexpr (Dim == 2) return 7.0 / (4.0 * std::numbers::pi * h * h);
    return 21.0 / (16.0 * std::numbers::pi * h * h * h);
  }
  double sigma;
};

template <int Dim>
using Kernel = std::variant<CubicSplineKernel<Dim>, WendlandC2Kernel<Dim>>;

enum class KernelType { cubic_spline, wendland_c2 };

template <int Dim>
Kernel<Dim> make_kernel(KernelType type, double h) {
  if (type == KernelType::cubic_spline) return CubicSplineKernel<Dim>(h);
  return WendlandC2Kernel<Dim>(h);
}

}  // namespace sloshsph
