// The 2-D pair loops, four pairs at a time, included by rates.cpp twice: in namespace baseline
// for the default target and in namespace avx2 under `#pragma GCC target("avx2")`, with
// SLOSHSPH_LANES_AVX2 saying which. Everything here is inlined into the two range functions at
// the end, so each copy is compiled for its own instruction set.
//
// A particle's pair k goes to lane k % 4; its last group is padded with the particle itself
// and a zero factor, which adds exactly zero. The lanes are added in a fixed order at the end.

SLOSHSPH_INLINE void lanes_sqrt(const Lanes& in, Lanes& out) {
#if SLOSHSPH_LANES_AVX2
  out = reinterpret_cast<Lanes>(_mm256_sqrt_pd(reinterpret_cast<__m256d>(in)));
#elif defined(__SSE2__)
  HalfLanes half[2];
  std::memcpy(half, &in, sizeof(Lanes));
  half[0] = reinterpret_cast<HalfLanes>(_mm_sqrt_pd(reinterpret_cast<__m128d>(half[0])));
  half[1] = reinterpret_cast<HalfLanes>(_mm_sqrt_pd(reinterpret_cast<__m128d>(half[1])));
  std::memcpy(&out, half, sizeof(Lanes));
#else
  for (std::uint32_t j = 0; j < lane_count; ++j) out[j] = std::sqrt(in[j]);
#endif
}

// The kernel factors of CubicSplineFactor / WendlandC2Factor in lanes: this copy's square root,
// the inverse distance, then the factors' own formulas.
template <class Factor>
SLOSHSPH_INLINE void kernel_factor(const Factor& k, const Lanes& r2, Lanes& r, Lanes& inverse_r,
                                   Lanes& out) {
  lanes_sqrt(r2, r);
  inverse_r = inverse_distance(r);
  out = k.of_distance(r, inverse_r);
}

template <bool Padded>
SLOSHSPH_INLINE void load_group(const Index* index, std::uint32_t k, std::uint32_t count,
                                Index self, PairGroup& g) {
  if constexpr (!Padded) {
    for (std::uint32_t j = 0; j < lane_count; ++j) g.b[j] = index[k + j];
  } else {
    for (std::uint32_t j = 0; j < lane_count; ++j) g.b[j] = k + j < count ? index[k + j] : self;
    // A compare rather than a store and a reload: no store-forwarding stall.
    const LaneMask lane = {0, 1, 2, 3};
    const Lanes one = {1.0, 1.0, 1.0, 1.0}, zero = {};
    g.keep = lane + static_cast<long long>(k) < static_cast<long long>(count) ? one : zero;
  }
}

// Each particle's row of the packed array (rates.cpp: packed_field): one 64-byte line, read
// with two 32-byte loads per neighbour and turned into lanes by a 4 x 4 transpose. Values are
// handed back through references: passing 32-byte vectors by value would change the calling
// convention between the two copies.
// Lanes {a, b}[I...]: GCC's and clang's spellings of one shuffle.
template <int I0, int I1, int I2, int I3>
SLOSHSPH_INLINE Lanes shuffle(const Lanes& a, const Lanes& b) {
#if defined(__clang__)
  return __builtin_shufflevector(a, b, I0, I1, I2, I3);
#else
  return __builtin_shuffle(a, b, LaneMask{I0, I1, I2, I3});
#endif
}

SLOSHSPH_INLINE void transpose(const Lanes& r0, const Lanes& r1, const Lanes& r2, const Lanes& r3,
                               Lanes& f0, Lanes& f1, Lanes& f2, Lanes& f3) {
  const Lanes t0 = shuffle<0, 4, 2, 6>(r0, r1), t1 = shuffle<1, 5, 3, 7>(r0, r1);
  const Lanes t2 = shuffle<0, 4, 2, 6>(r2, r3), t3 = shuffle<1, 5, 3, 7>(r2, r3);
  f0 = shuffle<0, 1, 4, 5>(t0, t2);
  f1 = shuffle<0, 1, 4, 5>(t1, t3);
  f2 = shuffle<2, 3, 6, 7>(t0, t2);
  f3 = shuffle<2, 3, 6, 7>(t1, t3);
}

// Fields [4 half, 4 half + 4) of the group's four rows, one lane per neighbour. Rows are
// 64-byte aligned, so each half is one aligned load.
SLOSHSPH_INLINE void gather_half(const double* packed, const PairGroup& g, int half, Lanes& f0,
                                 Lanes& f1, Lanes& f2, Lanes& f3) {
  const double* base = packed + 4 * half;
  transpose(*reinterpret_cast<const Lanes*>(base + packed_row * g.b[0]),
            *reinterpret_cast<const Lanes*>(base + packed_row * g.b[1]),
            *reinterpret_cast<const Lanes*>(base + packed_row * g.b[2]),
            *reinterpret_cast<const Lanes*>(base + packed_row * g.b[3]), f0, f1, f2, f3);
}

SLOSHSPH_INLINE void broadcast(double value, Lanes& out) {
  out = Lanes{value, value, value, value};
}

SLOSHSPH_INLINE double lane_sum(const Lanes& v) {  // in a fixed order
  return (v[0] + v[1]) + (v[2] + v[3]);
}

// The neighbours' kernel-correction matrices (Mat<2>, column-major: L00, L10, L01, L11), one
// lane per neighbour: four unaligned loads and a 4 x 4 transpose.
SLOSHSPH_INLINE void gather_matrices(const double* matrices, const PairGroup& g, Lanes& l00,
                                     Lanes& l10, Lanes& l01, Lanes& l11) {
  Lanes rows[lane_count];
  for (std::uint32_t j = 0; j < lane_count; ++j)
    std::memcpy(&rows[j], matrices + 4 * g.b[j], sizeof(Lanes));
  transpose(rows[0], rows[1], rows[2], rows[3], l00, l10, l01, l11);
}

SLOSHSPH_INLINE void gather_scalars(const double* values, const PairGroup& g, Lanes& out) {
  for (std::uint32_t j = 0; j < lane_count; ++j) out[j] = values[g.b[j]];
}

// One group's pairs through the momentum terms (forces.hpp), added to the lanes ax, ay.
// Corrected: the pressure term along the kernel-corrected gradients (extras.correction, with
// L_a at la); extras.viscous_scale, when set, scales the laminar term (ViscousCorrection).
template <bool Padded, Dissipation Damping, bool Laminar, bool Corrected, class Factor>
SLOSHSPH_INLINE void accelerate_group(const PairGroup& g, const double* row_a, const double* packed,
                                      const LaneExtras& extras, std::size_t a,
                                      const FluidMomentumTerms& terms, const Factor& kernel,
                                      double* factor_out, Lanes& ax, Lanes& ay) {
  PairScalars<Lanes> p;
  Lanes xb, yb, vxb, vyb;
  gather_half(packed, g, 0, xb, yb, vxb, vyb);
  gather_half(packed, g, 1, p.m_b, p.rho_b, p.pressure_b, p.inverse_rho_b);
  const Lanes rx = row_a[packed_x] - xb, ry = row_a[packed_y] - yb;
  const Lanes vx = row_a[packed_vx] - vxb, vy = row_a[packed_vy] - vyb;
  p.r2 = rx * rx + ry * ry;
  kernel_factor(kernel, p.r2, p.r, p.inverse_r, p.factor);
  if constexpr (Padded) p.factor *= g.keep;
  std::memcpy(factor_out, &p.factor, sizeof(Lanes));  // PairFactorCache, for the density rate
  p.v_dot_r = vx * rx + vy * ry;
  broadcast(row_a[packed_rho], p.rho_a);
  broadcast(row_a[packed_pressure], p.pressure_a);
  broadcast(row_a[packed_inverse_rho], p.inverse_rho_a);
  const MomentumCoefficients<Lanes> c = terms.coefficients<Damping, Laminar>(p);
  if constexpr (Corrected) {
    Lanes l00, l10, l01, l11;
    gather_matrices(extras.correction, g, l00, l10, l01, l11);
    const double* la = extras.correction + 4 * a;
    const LaneVector2<Lanes> lr_a{la[0] * rx + la[2] * ry, la[1] * rx + la[3] * ry};
    const LaneVector2<Lanes> lr_b{l00 * rx + l01 * ry, l10 * rx + l11 * ry};
    const LaneVector2<Lanes> pressure = terms.corrected_pressure.acceleration(p, lr_a, lr_b);
    ax += pressure.x;
    ay += pressure.y;
    if constexpr (Damping != Dissipation::none) {
      const Lanes radial = p.m_b * c.artificial * p.factor;
      ax += radial * rx;
      ay += radial * ry;
    }
  } else {
    Lanes gradient = c.pressure;
    if constexpr (Damping != Dissipation::none) gradient += c.artificial;
    const Lanes radial = p.m_b * gradient * p.factor;
    ax += radial * rx;
    ay += radial * ry;
  }
  if constexpr (Laminar) {
    Lanes tangential = p.m_b * c.velocity;
    if (extras.viscous_scale) {
      Lanes scale_a, scale_b;
      broadcast(extras.viscous_scale[a], scale_a);
      gather_scalars(extras.viscous_scale, g, scale_b);
      tangential *= ViscousCorrection::pair_scale(scale_a, scale_b);
    }
    ax += tangential * vx;
    ay += tangential * vy;
  }
}

// The neighbours' renormalised density gradients (Antuono), one lane per neighbour.
SLOSHSPH_INLINE void gather_gradients(const double* gradient, const PairGroup& g, Lanes& gx,
                                      Lanes& gy) {
  for (std::uint32_t j = 0; j < lane_count; ++j) {
    gx[j] = gradient[2 * g.b[j]];
    gy[j] = gradient[2 * g.b[j] + 1];
  }
}

// One group's pairs through the density terms (forces.hpp), added to the lanes of rate. The
// hydrostatic loop subtracts (gx, gy) . r_ab; the renormalised one (G_a + G_b) . r_ab / 2 with
// G_a = (gx, gy), weighted by the smaller support weight.
// Cached: the group's factors (padding included) from the acceleration loop at these positions.
// Corrected: the continuity along a corrected gradient (terms.continuity says which).
template <bool Padded, DiffusionLoop Diffuse, bool Cached, bool Corrected, class Factor>
SLOSHSPH_INLINE void density_group(const PairGroup& g, const double* row_a, const double* packed,
                                   const double* gradient, const DensityTerms& terms, double gx,
                                   double gy, const Factor& kernel, const double* cached_factor,
                                   const double* matrices, std::size_t a, Lanes& rate) {
  PairScalars<Lanes> p;
  Lanes xb, yb, vxb, vyb, weight_b;
  gather_half(packed, g, 0, xb, yb, vxb, vyb);
  gather_half(packed, g, 1, p.m_b, p.rho_b, p.volume_b, weight_b);
  const Lanes rx = row_a[packed_x] - xb, ry = row_a[packed_y] - yb;
  const Lanes vx = row_a[packed_vx] - vxb, vy = row_a[packed_vy] - vyb;
  p.r2 = rx * rx + ry * ry;
  if constexpr (Cached) {
    std::memcpy(&p.factor, cached_factor, sizeof(Lanes));
  } else {
    kernel_factor(kernel, p.r2, p.r, p.inverse_r, p.factor);
    if constexpr (Padded) p.factor *= g.keep;
  }
  if constexpr (!Corrected) {
    p.v_dot_r = vx * rx + vy * ry;
  } else {
    const ContinuityCorrection correction = terms.continuity.correction;
    // The corrected gradient's matrix (ContinuityTerm): L_a, (L_a + L_b) / 2 or L_b.
    const double* la = matrices + 4 * a;
    if (correction == ContinuityCorrection::consistent) {
      p.v_dot_r = corrected_approach(la[0], la[1], la[2], la[3], vx, vy, rx, ry);
    } else {
      Lanes l00, l10, l01, l11;
      gather_matrices(matrices, g, l00, l10, l01, l11);
      const CorrectionForm form = terms.continuity.form;
      l00 = conjugate_matrix(form, la[0], l00);
      l10 = conjugate_matrix(form, la[1], l10);
      l01 = conjugate_matrix(form, la[2], l01);
      l11 = conjugate_matrix(form, la[3], l11);
      p.v_dot_r = corrected_approach(l00, l10, l01, l11, vx, vy, rx, ry);
    }
  }
  rate += terms.continuity.density_rate(p);
  if constexpr (Diffuse == DiffusionLoop::hydrostatic) {
    const Lanes difference = row_a[packed_rho] - p.rho_b - (gx * rx + gy * ry);
    rate += terms.diffusion.density_rate(p, difference);
  } else if constexpr (Diffuse == DiffusionLoop::renormalised) {
    Lanes gbx, gby, weight_a;
    gather_gradients(gradient, g, gbx, gby);
    broadcast(row_a[packed_support_weight], weight_a);
    const Lanes difference =
        row_a[packed_rho] - p.rho_b - 0.5 * ((gx + gbx) * rx + (gy + gby) * ry);
    const Lanes weight = weight_a < weight_b ? weight_a : weight_b;
    rate += weight * terms.diffusion.density_rate(p, difference);
  }
}

// One group's pairs into the correction pass's sums (density rows: V_b in packed_volume).
template <bool Padded, bool Viscous, class Factor>
SLOSHSPH_INLINE void moment_group(const PairGroup& g, const double* row_a, const double* packed,
                                  const ViscousCorrection& viscous, const Factor& kernel,
                                  Lanes (&sums)[6]) {
  Lanes xb, yb, vxb, vyb, mb, rhob, volume_b, weight_b;
  gather_half(packed, g, 0, xb, yb, vxb, vyb);
  gather_half(packed, g, 1, mb, rhob, volume_b, weight_b);
  const Lanes rx = row_a[packed_x] - xb, ry = row_a[packed_y] - yb;
  const Lanes r2 = rx * rx + ry * ry;
  Lanes r, inverse_r, factor;
  kernel_factor(kernel, r2, r, inverse_r, factor);
  if constexpr (Padded) factor *= g.keep;
  const Lanes volume_factor = volume_b * factor;
  sums[0] -= volume_factor * rx * rx;
  sums[1] -= volume_factor * rx * ry;
  sums[2] -= volume_factor * ry * ry;
  const Lanes difference = volume_factor * (rhob - row_a[packed_rho]);
  sums[3] += difference * rx;
  sums[4] += difference * ry;
  if constexpr (Viscous) sums[5] += viscous.moment(factor, r2, volume_b);
}

// The correction pass's sums (rates.cpp, update_corrections) over the fluid pairs of particles
// [first, last), six per particle: the moment matrix M = sum_b V_b (x_b - x_a) (x) grad W as M00,
// M01, M11, then sum_b V_b (rho_b - rho_a) grad W and (Viscous) ViscousCorrection's m_a.
template <bool Viscous, class Factor>
void moment_range(std::size_t first, std::size_t last, const NeighbourList<2>& list,
                  const double* packed, const ViscousCorrection& viscous, const Factor& kernel,
                  double* out) {
  PairGroup g;
  for (std::size_t a = first; a < last; ++a) {
    const auto n = list.of(a);
    const Index self = static_cast<Index>(a);
    const double* row_a = packed + packed_row * a;
    Lanes sums[6] = {};
    std::uint32_t k = 0;
    for (; k + lane_count <= n.count; k += lane_count) {
      load_group<false>(n.index, k, n.count, self, g);
      moment_group<false, Viscous>(g, row_a, packed, viscous, kernel, sums);
    }
    if (k < n.count) {
      load_group<true>(n.index, k, n.count, self, g);
      moment_group<true, Viscous>(g, row_a, packed, viscous, kernel, sums);
    }
    for (std::size_t i = 0; i < 6; ++i) out[6 * a + i] = lane_sum(sums[i]);
  }
#if SLOSHSPH_LANES_AVX2
  _mm256_zeroupper();
#endif
}

// Accelerations from the fluid pairs (no body force, no walls) of particles [first, last).
// Each pair's kernel factor goes to factors.of(a) (PairFactorCache), for the next density rate.
template <Dissipation Damping, bool Laminar, bool Corrected, class Factor>
void acceleration_range(std::size_t first, std::size_t last, const NeighbourList<2>& list,
                        const double* packed, const LaneExtras& extras, const FluidMomentumTerms& c,
                        const Factor& kernel, PairFactorCache& factors, Vec<2>* out) {
  PairGroup g;
  for (std::size_t a = first; a < last; ++a) {
    const auto n = list.of(a);
    const Index self = static_cast<Index>(a);
    const double* row_a = packed + packed_row * a;
    double* factor_out = factors.of(a);
    Lanes ax = {}, ay = {};
    std::uint32_t k = 0;
    for (; k + lane_count <= n.count; k += lane_count) {
      load_group<false>(n.index, k, n.count, self, g);
      accelerate_group<false, Damping, Laminar, Corrected>(g, row_a, packed, extras, a, c, kernel,
                                                           factor_out + k, ax, ay);
    }
    if (k < n.count) {
      load_group<true>(n.index, k, n.count, self, g);
      accelerate_group<true, Damping, Laminar, Corrected>(g, row_a, packed, extras, a, c, kernel,
                                                          factor_out + k, ax, ay);
    }
    out[a] = Vec<2>(lane_sum(ax), lane_sum(ay));
  }
#if SLOSHSPH_LANES_AVX2
  _mm256_zeroupper();  // SSE code after dirty upper halves runs slowly on some CPUs (Zen 5)
#endif
}

// Density rates from the fluid pairs of particles [first, last).
// gradient: the renormalised density gradients (x, y per particle) of the renormalised loop.
// Cached: the kernel factors are read from factors (the acceleration loop's at these positions).
// Corrected: the continuity correction's matrices are at matrices.
template <DiffusionLoop Diffuse, bool Cached, bool Corrected, class Factor>
void density_rate_range(std::size_t first, std::size_t last, const NeighbourList<2>& list,
                        const double* packed, const double* gradient, const DensityTerms& c,
                        const Vec<2>& hydrostatic_gradient, const Factor& kernel,
                        const PairFactorCache& factors, const double* matrices, double* out) {
  PairGroup g;
  for (std::size_t a = first; a < last; ++a) {
    const auto n = list.of(a);
    const Index self = static_cast<Index>(a);
    const double* row_a = packed + packed_row * a;
    // The hydrostatic difference's g_h, or a's own renormalised gradient.
    double gx = hydrostatic_gradient[0], gy = hydrostatic_gradient[1];
    if constexpr (Diffuse == DiffusionLoop::renormalised) {
      gx = gradient[2 * a];
      gy = gradient[2 * a + 1];
    }
    const double* cached = nullptr;
    if constexpr (Cached) cached = factors.of(a);
    Lanes rate = {};
    std::uint32_t k = 0;
    for (; k + lane_count <= n.count; k += lane_count) {
      load_group<false>(n.index, k, n.count, self, g);
      density_group<false, Diffuse, Cached, Corrected>(g, row_a, packed, gradient, c, gx, gy,
                                                       kernel, Cached ? cached + k : nullptr,
                                                       matrices, a, rate);
    }
    if (k < n.count) {
      load_group<true>(n.index, k, n.count, self, g);
      density_group<true, Diffuse, Cached, Corrected>(g, row_a, packed, gradient, c, gx, gy, kernel,
                                                      Cached ? cached + k : nullptr, matrices, a,
                                                      rate);
    }
    out[a] = lane_sum(rate);
  }
#if SLOSHSPH_LANES_AVX2
  _mm256_zeroupper();
#endif
}

#if SLOSHSPH_LANES_AVX2
// NeighbourList::compact four candidates at a time: the same squared distances (dx^2 + dy^2,
// each exactly rounded) and the same test, so the same list. _mm256_hadd_pd leaves the
// distances in the lane order 0, 2, 1, 3; the table turns each accept mask into the kept
// candidates in their own order, which one permute moves to the front of the four.
struct CompactionTable {
  alignas(16) std::int32_t order[16][4];
  std::uint32_t kept[16];
};
constexpr CompactionTable make_compaction_table() {
  CompactionTable t{};
  constexpr int bit_of_candidate[4] = {0, 2, 1, 3};
  for (int mask = 0; mask < 16; ++mask) {
    std::uint32_t kept = 0;
    for (int j = 0; j < 4; ++j) {
      if (mask & (1 << bit_of_candidate[j])) t.order[mask][kept++] = j;
    }
    t.kept[mask] = kept;
  }
  return t;
}
constexpr CompactionTable compaction_table = make_compaction_table();

std::uint32_t compact_candidates(const Vec<2>& xa, const Index* candidate, std::uint32_t count,
                                 const Vec<2>* x, double support2, Index* out) {
  const __m128d xa_half = _mm_loadu_pd(xa.data());
  const __m256d xa_twice = _mm256_insertf128_pd(_mm256_castpd128_pd256(xa_half), xa_half, 1);
  const __m256d limit = _mm256_set1_pd(support2);
  std::uint32_t used = 0, k = 0;
  for (; k + 4 <= count; k += 4) {
    const Index* b = candidate + k;
    const __m256d p01 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(x[b[0]].data())),
                                             _mm_loadu_pd(x[b[1]].data()), 1);
    const __m256d p23 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(x[b[2]].data())),
                                             _mm_loadu_pd(x[b[3]].data()), 1);
    const __m256d d01 = _mm256_sub_pd(xa_twice, p01), d23 = _mm256_sub_pd(xa_twice, p23);
    const __m256d r2 = _mm256_hadd_pd(_mm256_mul_pd(d01, d01), _mm256_mul_pd(d23, d23));
    const int mask = _mm256_movemask_pd(_mm256_cmp_pd(r2, limit, _CMP_LT_OQ));
    const __m128i order =
        _mm_load_si128(reinterpret_cast<const __m128i*>(compaction_table.order[mask]));
    const __m128 four = _mm_castsi128_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(b)));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + used),
                     _mm_castps_si128(_mm_permutevar_ps(four, order)));
    used += compaction_table.kept[mask];
  }
  for (; k < count; ++k) {
    const Index b = candidate[k];
    out[used] = b;
    used += static_cast<std::uint32_t>((xa - x[b]).squaredNorm() < support2);
  }
  _mm256_zeroupper();
  return used;
}
#endif
