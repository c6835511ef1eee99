#include <gtest/gtest.h>

#include <cmath>

#include "sloshsph/kernels.hpp"

namespace sloshsph {
namespace {

// Sum of V_b W over a square lattice of spacing 1 around a point at `offset`.
template <class KernelT>
double lattice_sum(const KernelT& kernel, double ox, double oy) {
  double sum = 0.0;
  for (int i = -10; i <= 10; ++i) {
    for (int j = -10; j <= 10; ++j) sum += kernel.value(std::hypot(i - ox, j - oy));
  }
  return sum;
}

TEST(Kernels, CubicSplineIsNormalisedOnALattice) {
  for (const double h : {1.2, 1.3}) {
    const CubicSplineKernel<2> kernel(h);
    EXPECT_NEAR(lattice_sum(kernel, 0.0, 0.0), 1.0, 1e-3) << "h/dx = " << h;
    EXPECT_NEAR(lattice_sum(kernel, 0.3, 0.7), 1.0, 1e-3) << "h/dx = " << h;
  }
}

TEST(Kernels, WendlandIsNormalisedOnALatticeWithWideEnoughSupport) {
  // Wendland C2 converges more slowly with h/dx than the cubic spline on a lattice.
  for (const double h : {2.2, 2.5}) {
    const WendlandC2Kernel<2> kernel(h);
    EXPECT_NEAR(lattice_sum(kernel, 0.0, 0.0), 1.0, 1e-3) << "h/dx = " << h;
    EXPECT_NEAR(lattice_sum(kernel, 0.5, 0.25), 1.0, 1e-3) << "h/dx = " << h;
  }
}

// Integral of W over the plane (Dim 2) or space (Dim 3) by the midpoint rule in r.
template <int Dim, class KernelT>
double radial_integral(const KernelT& kernel) {
  const int steps = 20000;
  const double dr = kernel.support() / steps;
  double sum = 0.0;
  for (int i = 0; i < steps; ++i) {
    const double r = (i + 0.5) * dr;
    const double shell = Dim == 2 ? 2.0 * M_PI * r : 4.0 * M_PI * r * r;
    sum += shell * kernel.value(r) * dr;
  }
  return sum;
}

TEST(Kernels, IntegrateToOneIn2DAnd3D) {
  EXPECT_NEAR(radial_integral<2>(CubicSplineKernel<2>(0.7)), 1.0, 1e-6);
  EXPECT_NEAR(radial_integral<2>(WendlandC2Kernel<2>(0.7)), 1.0, 1e-6);
  EXPECT_NEAR(radial_integral<3>(CubicSplineKernel<3>(0.7)), 1.0, 1e-6);
  EXPECT_NEAR(radial_integral<3>(WendlandC2Kernel<3>(0.7)), 1.0, 1e-6);
}

template <class KernelT>
void check_gradient(const KernelT& kernel) {
  for (double r = 0.05; r < kernel.support(); r += 0.037) {
    const double eps = 1e-6;
    const double numeric = (kernel.value(r + eps) - kernel.value(r - eps)) / (2 * eps);
    EXPECT_NEAR(kernel.factor(r) * r, numeric, 1e-6 * std::abs(kernel.value(0.0)) + 1e-7)
        << "r = " << r;
  }
  EXPECT_EQ(kernel.value(kernel.support()), 0.0);
  EXPECT_EQ(kernel.factor(kernel.support() * 1.0001), 0.0);
}

TEST(Kernels, GradientMatchesFiniteDifferences) {
  check_gradient(CubicSplineKernel<2>(0.5));
  check_gradient(WendlandC2Kernel<2>(0.5));
  check_gradient(CubicSplineKernel<3>(0.5));
  check_gradient(WendlandC2Kernel<3>(0.5));
}

TEST(Kernels, GradientIsAntisymmetric) {
  const WendlandC2Kernel<2> kernel(0.3);
  const Vec<2> xa(0.1, 0.2), xb(0.25, 0.05);
  const Vec<2> ab = xa - xb, ba = xb - xa;
  const Vec<2> grad_a = kernel.gradient(ab, ab.norm());
  const Vec<2> grad_b = kernel.gradient(ba, ba.norm());
  EXPECT_EQ(grad_a.x(), -grad_b.x());
  EXPECT_EQ(grad_a.y(), -grad_b.y());
  EXPECT_LT(grad_a.dot(ab), 0.0);  // decreasing with distance
}

}  // namespace
}  // namespace sloshsph
