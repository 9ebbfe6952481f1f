// SPDX-License-Identifier: BSD-3-Clause
// Test helpers shared by the preintegration tests: random transfer functions
// and an independent, straightforward quadrature of the emission-absorption
// equation. The quadrature uses only the raw entries and the documented
// model, none of the code under test.
#ifndef apv_PreintegrationReference_h
#define apv_PreintegrationReference_h

#include "TransferFunctionTable.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <vector>

namespace apvtest
{

struct RawTF
{
  std::vector<std::array<double, 3>> Colors;
  std::vector<double> Opacities;
  double Unit = 1.0;
};

/// Random transfer function with step edges (opacity jumping from 0 to 1
/// between adjacent entries) and fully opaque entries.
inline RawTF RandomTF(int n, unsigned seed, double unit)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  RawTF tf;
  tf.Unit = unit;
  tf.Colors.resize(n);
  tf.Opacities.resize(n);
  for (int k = 0; k < n; ++k)
  {
    tf.Colors[k] = { u(rng), u(rng), u(rng) };
    const double pick = u(rng);
    if (pick < 0.25)
    {
      tf.Opacities[k] = 0.0;
    }
    else if (pick < 0.35)
    {
      tf.Opacities[k] = 1.0;
    }
    else if (pick < 0.7)
    {
      tf.Opacities[k] = 0.05 * u(rng);
    }
    else
    {
      tf.Opacities[k] = u(rng);
    }
  }
  // A few explicit step edges 0 -> 1.
  for (int k = 1; k + 1 < n; k += std::max(2, n / 6))
  {
    tf.Opacities[k] = 0.0;
    tf.Opacities[k + 1] = 1.0;
  }
  return tf;
}

inline apv::TransferFunctionTable MakeTF(const RawTF& raw, double smin = 0.0, double smax = 1.0)
{
  return apv::TransferFunctionTable(raw.Colors, raw.Opacities, smin, smax, raw.Unit);
}

/// Premultiplied RGBA of a segment whose fractional scalar index ramps
/// linearly from x0 (front) to x1 (back) over `length` world units, colour
/// and extinction interpolated linearly between entries. Tiny steps
/// composited front to back, each evaluated at its midpoint: at most 1/64 of
/// a bin and an optical depth of at most 2e-4 per step; the walk stops once
/// the transmittance is below 1e-13.
inline std::array<double, 4> ReferenceRamp(const RawTF& raw, double x0, double x1, double length)
{
  const int n = static_cast<int>(raw.Opacities.size());
  std::vector<double> tau(n);
  for (int k = 0; k < n; ++k)
  {
    const double o = std::min(raw.Opacities[k], apv::TransferFunctionTable::MaxOpacity);
    tau[k] = -std::log(1.0 - o) / raw.Unit;
  }
  auto lerp = [n](const auto& value, double x)
  {
    const int k = std::min(static_cast<int>(x), n - 2);
    const double f = x - k;
    return value(k) + f * (value(k + 1) - value(k));
  };
  auto tauAt = [&](double x) { return lerp([&](int k) { return tau[k]; }, x); };

  // Pieces between the integer crossings of the ramp.
  std::vector<double> cuts{ x0 };
  if (x1 > x0)
  {
    for (double c = std::floor(x0) + 1.0; c < x1; c += 1.0)
    {
      cuts.push_back(c);
    }
  }
  else
  {
    for (double c = std::ceil(x0) - 1.0; c > x1; c -= 1.0)
    {
      cuts.push_back(c);
    }
  }
  cuts.push_back(x1);

  std::array<double, 4> c{ 0.0, 0.0, 0.0, 0.0 };
  double transmittance = 1.0;
  const double span = std::fabs(x1 - x0);
  for (std::size_t p = 0; p + 1 < cuts.size() && transmittance > 1e-13; ++p)
  {
    const double a = cuts[p];
    const double b = cuts[p + 1];
    const double pieceLength = span > 0.0 ? length * std::fabs(b - a) / span : length;
    const double maxTau = std::max(tauAt(a), tauAt(b));
    double h = pieceLength / 64.0;
    if (maxTau * h > 2e-4)
    {
      h = 2e-4 / maxTau;
    }
    const long steps = std::max(1L, static_cast<long>(std::ceil(pieceLength / h)));
    const double dt = pieceLength / steps;
    for (long s = 0; s < steps && transmittance > 1e-13; ++s)
    {
      const double x = a + (s + 0.5) / steps * (b - a);
      const double alpha = -std::expm1(-tauAt(x) * dt);
      for (int ch = 0; ch < 3; ++ch)
      {
        c[ch] += transmittance * alpha * lerp([&](int k) { return raw.Colors[k][ch]; }, x);
      }
      c[3] += transmittance * alpha;
      transmittance *= 1.0 - alpha;
    }
  }
  return c;
}

/// Premultiplied RGBA along a ray through any scalar field: valueAt(t) is
/// the scalar at the ray parameter t (world units); colour and extinction
/// are interpolated linearly between the entries of `raw`, spread over
/// [smin, smax] and clamped outside it (the documented model). Midpoint
/// rule at steps of at most `step` over [t0, t1]; stops once the
/// transmittance is below 1e-13.
template <typename ValueAt>
std::array<double, 4> ReferenceAlong(const RawTF& raw, double smin, double smax,
  const ValueAt& valueAt, double t0, double t1, double step)
{
  const int n = static_cast<int>(raw.Opacities.size());
  std::array<double, 4> c{ 0.0, 0.0, 0.0, 0.0 };
  if (!(t1 > t0))
  {
    return c;
  }
  const long steps = std::max(1L, static_cast<long>(std::ceil((t1 - t0) / step)));
  const double dt = (t1 - t0) / steps;
  double transmittance = 1.0;
  for (long s = 0; s < steps && transmittance > 1e-13; ++s)
  {
    const double v = valueAt(t0 + (s + 0.5) * dt);
    const double x = std::min(std::max((v - smin) / (smax - smin) * (n - 1), 0.0), n - 1.0);
    const int k = std::min(static_cast<int>(x), n - 2);
    const double f = x - k;
    auto tau = [&](int e)
    {
      return -std::log1p(-std::min(raw.Opacities[e], apv::TransferFunctionTable::MaxOpacity)) /
        raw.Unit;
    };
    const double alpha = -std::expm1(-((1.0 - f) * tau(k) + f * tau(k + 1)) * dt);
    for (int ch = 0; ch < 3; ++ch)
    {
      c[ch] += transmittance * alpha * ((1.0 - f) * raw.Colors[k][ch] + f * raw.Colors[k + 1][ch]);
    }
    c[3] += transmittance * alpha;
    transmittance *= 1.0 - alpha;
  }
  return c;
}

} // namespace apvtest

#endif
