// SPDX-License-Identifier: BSD-3-Clause
// The preintegration table's build kernel, compiled once per instruction set
// (see PreintegrationKernel.h): each including .cxx defines
// APV_PREINTEGRATION_KERNEL, the namespace of its copy. Everything else is
// in an anonymous namespace, so the copies do not collide.
//
// This file belongs to the VTK-free core: plain C++ only.
#ifndef APV_PREINTEGRATION_KERNEL
#error "define APV_PREINTEGRATION_KERNEL before including PreintegrationKernel.txx"
#endif
// APV_PREINTEGRATION_WIDE: 1 where the includer raised the instruction set to
// x86-64-v3 (AVX2 and FMA; GCC does not define __AVX2__ for a target pragma
// in C++), 0 for the baseline.
#ifndef APV_PREINTEGRATION_WIDE
#error "define APV_PREINTEGRATION_WIDE (0 or 1) before including PreintegrationKernel.txx"
#endif

#include "Inline.h"
#include "PreintegrationKernel.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

namespace apv
{
namespace APV_PREINTEGRATION_KERNEL
{
namespace
{

// ---------------------------------------------------------------------------
// One bin of the accurate mode.
//
// Inside a bin [k, k+1] of the transfer function the scalar, hence colour and
// extinction, vary linearly along the segment. In the bin's own coordinate
// u in [0, 1] (thickness l) the optical depth density is a + (b - a) u with
// a = l tau_k, b = l tau_(k+1), the optical depth to u is
// tau(u) = a u + kappa u^2 with kappa = (b - a) / 2, and the total is
// Y = (a + b) / 2. With F(u) = 1 - exp(-tau(u)):
//   opacity  alpha = 1 - exp(-Y)
//   colour   C     = c_k alpha + (c_(k+1) - c_k) M,  M = int_0^1 u dF(u)
// and, integrating by parts, M = G - exp(-Y) with G = int_0^1 exp(-tau(u)) du.
// G = K(a, kappa) - exp(-Y) K(b, kappa), K(x, kappa) = int_0^inf exp(-x v - kappa v^2) dv,
// which is (1/s) Phi(x / (2 s)), s = sqrt|kappa|, Phi+ = (sqrt(pi)/2) erfcx
// for kappa > 0 and Phi- = Dawson's function for kappa < 0 (the analytic
// continuation; the combination is exact for either sign). Travelling the
// bin backwards swaps a and b and flips the sign of kappa.
// ---------------------------------------------------------------------------

// Phi+ and Phi- on [0, 16], cubic Hermite with exact derivatives
// (Phi+' = 2 y Phi+ - 1, Phi-' = 1 - 2 y Phi-): relative error about 3e-10.
constexpr int PhiPerUnit = 128;
constexpr int PhiNodes = 16 * PhiPerUnit + 1;

class PhiTable
{
public:
  PhiTable()
    : V(4 * PhiNodes)
  {
    const double h = 1.0 / PhiPerUnit;
    const double halfSqrtPi = 0.5 * std::sqrt(std::acos(-1.0));
    // Dawson's function by the exact recurrence
    // F(y1) = exp(y0^2 - y1^2) F(y0) + int_y0^y1 exp(t^2 - y1^2) dt, the
    // integral by 5-point Gauss-Legendre (the integrand is smooth over a
    // step; the factor exp(y0^2 - y1^2) <= 1 damps earlier errors).
    const double gx[5] = { -0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
      0.9061798459386640 };
    const double gw[5] = { 0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
      0.4786286704993665, 0.2369268850561891 };
    double dawson = 0.0;
    for (int k = 0; k < PhiNodes; ++k)
    {
      const double y = k * h;
      if (k > 0)
      {
        const double y0 = (k - 1) * h;
        double integral = 0.0;
        for (int g = 0; g < 5; ++g)
        {
          const double t = y0 + 0.5 * h * (gx[g] + 1.0);
          integral += gw[g] * std::exp((t - y) * (t + y));
        }
        dawson = std::exp((y0 - y) * (y0 + y)) * dawson + 0.5 * h * integral;
      }
      const double plus = halfSqrtPi * std::exp(y * y) * std::erfc(y);
      this->V[4 * k + 0] = plus;
      this->V[4 * k + 1] = h * (2.0 * y * plus - 1.0);
      this->V[4 * k + 2] = dawson;
      this->V[4 * k + 3] = h * (1.0 - 2.0 * y * dawson);
    }
  }

  void Eval(double y, double& plus, double& minus) const
  {
    double t = y * PhiPerUnit;
    int k = static_cast<int>(t);
    k = k < PhiNodes - 2 ? k : PhiNodes - 2;
    t -= k;
    const double t2 = t * t;
    const double t3 = t2 * t;
    const double h01 = 3.0 * t2 - 2.0 * t3;
    const double h00 = 1.0 - h01;
    const double h10 = t3 - 2.0 * t2 + t;
    const double h11 = t3 - t2;
    const double* v = &this->V[4 * k];
    plus = h00 * v[0] + h10 * v[1] + h01 * v[4] + h11 * v[5];
    minus = h00 * v[2] + h10 * v[3] + h01 * v[6] + h11 * v[7];
  }

  // Node k: Phi+, h Phi+', Phi-, h Phi-' at y = k / PhiPerUnit.
  const double* Node(int k) const { return this->V.data() + 4 * k; }

private:
  std::vector<double> V;
};

const PhiTable& GetPhiTable()
{
  static const PhiTable table;
  return table;
}

// Below this total optical depth M comes from its Taylor series instead,
// since G - exp(-Y) cancels there:
//   M = sum_p (-1)^(p-1)/p! (Y^p - J_p),  J_p = int_0^1 tau(u)^p du,
// a polynomial in a and kappa: M = sum_j a^j Q_j(kappa),
// Q_j(kappa) = sum_(p >= max(j,1)) D[p][j] kappa^(p-j),
// D[p][j] = (-1)^(p-1) C(p,j)/p! (2p-j)/(2p-j+1). Truncation leaves a relative
// error of about 3 Y^SeriesOrder / (SeriesOrder+1)!, 4e-9 at the limit; the
// closed form just above the limit is good to about 1e-7 relative (its
// cancellation grows like 1/Y), far below what float storage keeps.
constexpr double SeriesLimit = 0.02;
constexpr int SeriesOrder = 4;

struct SeriesCoefficients
{
  // Q[j][m]: coefficient of a^j kappa^m.
  double Q[SeriesOrder + 1][SeriesOrder + 1] = {};
  SeriesCoefficients()
  {
    double fact = 1.0;
    for (int p = 1; p <= SeriesOrder; ++p)
    {
      fact *= p;
      const double sign = p % 2 == 1 ? 1.0 : -1.0;
      double binom = 1.0;
      for (int j = 0; j <= p; ++j)
      {
        this->Q[j][p - j] = sign * binom / fact * (2.0 * p - j) / (2.0 * p - j + 1.0);
        binom = binom * (p - j) / (j + 1);
      }
    }
  }
};

const SeriesCoefficients& GetSeriesCoefficients()
{
  static const SeriesCoefficients coefficients;
  return coefficients;
}

// What IntegrateBin needs of bin k that does not depend on the thickness l,
// computed once per build. With them a bin costs one exp and no square root
// or division: s = sqrt(l) sqrt|h|, y = x / (2 s) = sqrt(l) tau / (2 sqrt|h|).
struct BinConstants
{
  double Tau0;      // tau_k
  double Tau1;      // tau_(k+1)
  double Mean;      // (tau_k + tau_(k+1)) / 2: Y = l Mean
  double HalfDelta; // h = (tau_(k+1) - tau_k) / 2: kappa = l h
  double InvRootH;  // 1 / sqrt|h| (inf when h = 0)
  double Y0;        // tau_k / (2 sqrt|h|): y_a = sqrt(l) Y0 (inf when h = 0)
  double Y1;        // tau_(k+1) / (2 sqrt|h|)
  double InvTau0;   // 1 / tau_k (inf when 0)
  double InvTau1;   // 1 / tau_(k+1)
};

BinConstants MakeBinConstants(double tau0, double tau1)
{
  const double inf = std::numeric_limits<double>::infinity();
  BinConstants c;
  c.Tau0 = tau0;
  c.Tau1 = tau1;
  c.Mean = 0.5 * (tau0 + tau1);
  c.HalfDelta = 0.5 * (tau1 - tau0);
  const double absH = std::fabs(c.HalfDelta);
  c.InvRootH = absH > 0.0 ? 1.0 / std::sqrt(absH) : inf;
  // With h = 0 the extinction is constant and only the asymptotic branch
  // (y > 16) may run; inf sends it there even for tau = 0 (0 * inf is NaN).
  c.Y0 = absH > 0.0 ? 0.5 * tau0 * c.InvRootH : inf;
  c.Y1 = absH > 0.0 ? 0.5 * tau1 * c.InvRootH : inf;
  c.InvTau0 = tau0 > 0.0 ? 1.0 / tau0 : inf;
  c.InvTau1 = tau1 > 0.0 ? 1.0 / tau1 : inf;
  return c;
}

// ---------------------------------------------------------------------------
// The bin integral, written once for a lane type V: double (one thickness)
// ... (always inlined into the kernel's own functions: a template
// instantiated outside the target pragma's reach would otherwise be
// compiled for the baseline, and return its vectors by a changed ABI)
// or, in the x86-64-v3 copy, VD (the four thicknesses of a block of slices
// in one vector of doubles). Branches become lane-wise selects, and a
// branch no lane takes is skipped, so for double this is plain scalar code.
// (With SSE2 alone the 32-byte vectors are split and shuffled through
// memory, slower than four scalar calls: the baseline copy integrates lane
// by lane.)
// ---------------------------------------------------------------------------
template <typename V>
struct LaneOps;

template <>
struct LaneOps<double>
{
  static constexpr int Count = 1;
  static double Splat(double x) { return x; }
  static double Get(double v, int) { return v; }
  static void Set(double& v, int, double x) { v = x; }
  static bool Any(bool m) { return m; }
  static bool All(bool m) { return m; }
  static double Select(bool m, double a, double b) { return m ? a : b; }
  static double Gather(const double* const* rows, int c) { return rows[0][c]; }
};

#if APV_PREINTEGRATION_WIDE
using VD = double __attribute__((vector_size(32)));
using VDMask = decltype(VD{} < VD{});

template <>
struct LaneOps<VD>
{
  static constexpr int Count = 4;
  static VD Splat(double x) { return VD{ x, x, x, x }; }
  static double Get(const VD& v, int l) { return v[l]; }
  static void Set(VD& v, int l, double x) { v[l] = x; }
  static bool Any(const VDMask& m) { return (m[0] | m[1] | m[2] | m[3]) != 0; }
  static bool All(const VDMask& m) { return (m[0] & m[1] & m[2] & m[3]) != 0; }
  static VD Select(const VDMask& m, const VD& a, const VD& b) { return m ? a : b; }
  static VD Gather(const double* const* rows, int c)
  {
    return VD{ rows[0][c], rows[1][c], rows[2][c], rows[3][c] };
  }
};
#endif

// The thickness l of each lane and what the integral needs of it, once per
// (slice block, d).
template <typename V>
struct ThicknessOf
{
  V L, InvL, RootL, InvRootL;
};

template <typename V>
APV_ALWAYS_INLINE ThicknessOf<V> MakeThickness(const double* lengths)
{
  using Ops = LaneOps<V>;
  ThicknessOf<V> th{ Ops::Splat(0.0), Ops::Splat(0.0), Ops::Splat(0.0), Ops::Splat(0.0) };
  for (int l = 0; l < Ops::Count; ++l)
  {
    const double root = std::sqrt(lengths[l]);
    Ops::Set(th.L, l, lengths[l]);
    Ops::Set(th.InvL, l, 1.0 / lengths[l]);
    Ops::Set(th.RootL, l, root);
    Ops::Set(th.InvRootL, l, 1.0 / root);
  }
  return th;
}

template <typename V>
struct BinOpticsOf
{
  V Alpha;
  V Transmittance;
  V MomentForward;  // M travelling from k to k + 1
  V MomentBackward; // M travelling from k + 1 to k
};

// M = sum_j x^j Q_j(kappa), Horner in both (short dependency chains).
template <typename V>
APV_ALWAYS_INLINE V SeriesMoment(const SeriesCoefficients& sc, const V& x, const V& kappa)
{
  V m = LaneOps<V>::Splat(0.0);
  for (int j = SeriesOrder; j >= 0; --j)
  {
    V qj = LaneOps<V>::Splat(0.0);
    for (int k = SeriesOrder - j; k >= 0; --k)
    {
      qj = qj * kappa + sc.Q[j][k];
    }
    m = m * x + qj;
  }
  return m;
}

// Phi+ and Phi- at y (lanes beyond 16 give the value at 16; unused there),
// cubic Hermite between the table's nodes.
template <typename V>
APV_ALWAYS_INLINE void PhiEval(const PhiTable& phi, const V& y, V& plus, V& minus)
{
  using Ops = LaneOps<V>;
  V t = Ops::Select(y < 16.0, y * static_cast<double>(PhiPerUnit), Ops::Splat(16.0 * PhiPerUnit));
  const double* node[Ops::Count];
  for (int l = 0; l < Ops::Count; ++l)
  {
    int k = static_cast<int>(Ops::Get(t, l));
    k = k < PhiNodes - 2 ? k : PhiNodes - 2;
    Ops::Set(t, l, Ops::Get(t, l) - k);
    node[l] = phi.Node(k);
  }
  V v[8];
  for (int c = 0; c < 8; ++c)
  {
    v[c] = Ops::Gather(node, c);
  }
  const V t2 = t * t;
  const V t3 = t2 * t;
  const V h01 = 3.0 * t2 - 2.0 * t3;
  const V h00 = 1.0 - h01;
  const V h10 = t3 - 2.0 * t2 + t;
  const V h11 = t3 - t2;
  plus = h00 * v[0] + h10 * v[1] + h01 * v[4] + h11 * v[5];
  minus = h00 * v[2] + h10 * v[3] + h01 * v[6] + h11 * v[7];
}

// K(x, kappa) and K(x, -kappa): from the Phi table below y = x / (2 s) =
// 16, and above from the asymptotic series sum_m (-1)^m (2m)!/m! z^m / x,
// z = kappa / x^2, |z| < 1/1024, whose seven terms leave less than 2e-14.
// invX = 1 / x, invS = 1 / s.
template <typename V>
APV_ALWAYS_INLINE void KValues(const PhiTable& phi, const V& y, const V& invX, const V& invS,
  const V& kappa, V& kPlus, V& kMinus)
{
  using Ops = LaneOps<V>;
  const auto asymptotic = y > 16.0;
  V tablePlus = Ops::Splat(0.0), tableMinus = Ops::Splat(0.0);
  if (!Ops::All(asymptotic))
  {
    V erfcxTerm = Ops::Splat(0.0), dawsonTerm = Ops::Splat(0.0);
    PhiEval(phi, y, erfcxTerm, dawsonTerm);
    const auto positive = kappa > 0.0;
    tablePlus = Ops::Select(positive, erfcxTerm, dawsonTerm) * invS;
    tableMinus = Ops::Select(positive, dawsonTerm, erfcxTerm) * invS;
  }
  if (Ops::Any(asymptotic))
  {
    const V z = kappa * invX * invX;
    const V z2 = z * z;
    const V even = 1.0 + z2 * (12.0 + z2 * (1680.0 + z2 * 665280.0));
    const V odd = z * (2.0 + z2 * (120.0 + z2 * 30240.0));
    kPlus = Ops::Select(asymptotic, invX * (even - odd), tablePlus);
    kMinus = Ops::Select(asymptotic, invX * (even + odd), tableMinus);
  }
  else
  {
    kPlus = tablePlus;
    kMinus = tableMinus;
  }
}

// One bin crossed in each lane's thickness, both directions. Not for a
// transparent bin (Mean = 0): the caller skips those.
template <typename V>
APV_ALWAYS_INLINE BinOpticsOf<V> IntegrateBin(const PhiTable& phi, const SeriesCoefficients& sc,
  const BinConstants& bin, const ThicknessOf<V>& th)
{
  using Ops = LaneOps<V>;
  BinOpticsOf<V> o;
  const V total = th.L * bin.Mean;
  const V kappa = th.L * bin.HalfDelta;
  const auto series = total < SeriesLimit;
  V seriesAlpha = Ops::Splat(0.0), seriesForward = Ops::Splat(0.0),
    seriesBackward = Ops::Splat(0.0);
  if (Ops::Any(series))
  {
    // alpha = 1 - exp(-Y) by its own series (1 - exp(-Y) would lose the
    // relative precision the improved mode's chroma needs); 8 terms leave
    // 1e-20 at the limit.
    constexpr double c[8] = { 1.0, -1.0 / 2, 1.0 / 6, -1.0 / 24, 1.0 / 120, -1.0 / 720, 1.0 / 5040,
      -1.0 / 40320 };
    V alpha = Ops::Splat(c[7]);
    for (int p = 6; p >= 0; --p)
    {
      alpha = alpha * total + c[p];
    }
    seriesAlpha = alpha * total;
    // Backward: a and b swap, kappa changes sign.
    seriesForward = SeriesMoment<V>(sc, th.L * bin.Tau0, kappa);
    seriesBackward = SeriesMoment<V>(sc, th.L * bin.Tau1, -kappa);
    if (Ops::All(series))
    {
      o.Alpha = seriesAlpha;
      o.Transmittance = 1.0 - seriesAlpha;
      o.MomentForward = seriesForward;
      o.MomentBackward = seriesBackward;
      return o;
    }
  }
  V t = Ops::Splat(0.0);
  for (int l = 0; l < Ops::Count; ++l)
  {
    Ops::Set(t, l, std::exp(-Ops::Get(total, l)));
  }
  const V alpha = 1.0 - t;
  const V invS = th.InvRootL * bin.InvRootH;
  V kaPlus = Ops::Splat(0.0), kaMinus = Ops::Splat(0.0), kbPlus = Ops::Splat(0.0),
    kbMinus = Ops::Splat(0.0);
  KValues<V>(phi, th.RootL * bin.Y0, th.InvL * bin.InvTau0, invS, kappa, kaPlus, kaMinus);
  KValues<V>(phi, th.RootL * bin.Y1, th.InvL * bin.InvTau1, invS, kappa, kbPlus, kbMinus);
  // 0 <= M <= alpha; the clamp only removes rounding noise.
  const V zero = Ops::Splat(0.0);
  const V forwardRaw = (kaPlus - t * kbPlus) - t;
  const V backwardRaw = (kbMinus - t * kaMinus) - t;
  const V forwardLow = Ops::Select(forwardRaw > 0.0, forwardRaw, zero);
  const V backwardLow = Ops::Select(backwardRaw > 0.0, backwardRaw, zero);
  const V forward = Ops::Select(forwardLow < alpha, forwardLow, alpha);
  const V backward = Ops::Select(backwardLow < alpha, backwardLow, alpha);
  o.Alpha = Ops::Select(series, seriesAlpha, alpha);
  o.Transmittance = Ops::Select(series, 1.0 - seriesAlpha, t);
  o.MomentForward = Ops::Select(series, seriesForward, forward);
  o.MomentBackward = Ops::Select(series, seriesBackward, backward);
  return o;
}

// ---------------------------------------------------------------------------
// Building. One work item is a block of up to four consecutive slices (one
// block of the chroma table) and a range of d = |j - i|. The block's slices
// run in the four lanes of a float vector: for a fixed d they share the
// window length, so every loop, counter and branch below is shared and only
// the values differ, and the four results of one entry (i, j) are exactly
// one 64-byte line of the chroma table, written once and completely.
//
// For a fixed d every entry is a window of w consecutive elements (accurate:
// the d bins crossed, each of thickness L / d; paper: the d + 1 entries with
// the opacity correction). Windows come from block suffixes and prefixes
// (blocks of w elements): two compositions per window and direction, no
// subtraction, so opaque entries stay stable.
//
// Element lanes: forward colour and opacity F (front to back in increasing
// index) and backward colour and transmittance B (decreasing index), both
// premultiplied; they differ when the colour varies within a bin. Opacity and
// transmittance are kept apart so that each keeps its relative precision
// (opacity for the chroma of thin entries, transmittance for opaque ones).
//
// The vectors are GCC/Clang vector extensions: SSE on x86-64, NEON or plain
// code elsewhere, from the same source.
// ---------------------------------------------------------------------------
using VF = float __attribute__((vector_size(16)));
constexpr int kLanes = 4;
constexpr int kChromaBlock = preintegration::ChromaBlock;
static_assert(kLanes == kChromaBlock, "one lane per slice of a chroma block");

inline VF Splat(float x)
{
  return VF{ x, x, x, x };
}

struct ElementLanes
{
  VF F[4]; // forward r, g, b, opacity
  VF B[4]; // backward r, g, b, transmittance
};

// Rows of a 4 x 4 matrix in place: rows become columns.
inline void Transpose(VF (&m)[4])
{
#if defined(__SSE__)
  __m128 r0 = reinterpret_cast<__m128>(m[0]);
  __m128 r1 = reinterpret_cast<__m128>(m[1]);
  __m128 r2 = reinterpret_cast<__m128>(m[2]);
  __m128 r3 = reinterpret_cast<__m128>(m[3]);
  _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
  m[0] = reinterpret_cast<VF>(r0);
  m[1] = reinterpret_cast<VF>(r1);
  m[2] = reinterpret_cast<VF>(r2);
  m[3] = reinterpret_cast<VF>(r3);
#else
  for (int a = 0; a < 4; ++a)
  {
    for (int b = a + 1; b < 4; ++b)
    {
      const float t = m[a][b];
      m[a][b] = m[b][a];
      m[b][a] = t;
    }
  }
#endif
}

// 16 bytes to p (16-byte aligned), bypassing the cache where possible: the
// chroma table is larger than the caches and not read back by the build, so
// this skips reading each destination line from memory before writing it.
inline void StreamStore(float* p, VF v)
{
#if defined(__SSE__)
  _mm_stream_ps(p, reinterpret_cast<__m128>(v));
#else
  std::memcpy(p, &v, sizeof v);
#endif
}

inline void StoreFence()
{
#if defined(__SSE__)
  _mm_sfence();
#endif
}

struct BuildContext
{
  const TransferFunctionTable* TF;
  const PreintegrationSettings* Settings;
  const PhiTable* Phi;
  const SeriesCoefficients* Series;
  const BinConstants* Bins;
  const std::array<float, 4>* Colors; // rgb_k, 0
  int N;
  int Q;
  float* Data;   // null unless the entries are stored
  float* Chroma; // null unless the improved mode
};

// One block of slices, seen by every item that works on it.
struct SliceBlock
{
  int First = 0;              // its first slice
  int Count = 0;              // slices in it, 1 .. 4
  double Length[kLanes] = {}; // world length of each lane's slice
  VF Valid;                   // 1 in the lanes of existing slices, 0 past the last one
};

SliceBlock MakeSliceBlock(const BuildContext& ctx, int block)
{
  SliceBlock b;
  b.First = kChromaBlock * block;
  b.Count = std::min(kChromaBlock, ctx.Q - b.First);
  const double norm = ctx.Settings->NormalisationLength;
  for (int t = 0; t < kLanes; ++t)
  {
    // Lanes past the last slice repeat it (finite values, dropped on output).
    const int r = b.First + std::min(t, b.Count - 1);
    b.Length[t] = ctx.Settings->Quantizer.SliceDepth(r) * norm;
    b.Valid[t] = t < b.Count ? 1.0f : 0.0f;
  }
  return b;
}

// Per thread, in memory the caller allocated (ScratchBytes), so that nothing
// inside a thread allocates: the elements and suffixes of the current d, the
// bin constants and the colours.
struct Scratch
{
  ElementLanes* Elements;
  ElementLanes* Suffix;
  BinConstants* Bins;
  std::array<float, 4>* Colors;
};

Scratch ScratchAt(void* memory, int n)
{
  char* p = static_cast<char*>(memory);
  Scratch s;
  s.Elements = reinterpret_cast<ElementLanes*>(p);
  p += sizeof(ElementLanes) * n;
  s.Suffix = reinterpret_cast<ElementLanes*>(p);
  p += sizeof(ElementLanes) * n;
  s.Bins = reinterpret_cast<BinConstants*>(p);
  p += sizeof(BinConstants) * n;
  s.Colors = reinterpret_cast<std::array<float, 4>*>(p);
  return s;
}

// Writes entry (i, j) of the block's slices: rgba[c] holds channel c of
// every lane. To the RGBA table if it is kept, and as chroma (colour over
// opacity, weight 1; nothing and weight 0 for a transparent entry) to the
// chroma table, one complete line.
inline void EmitEntry(
  const BuildContext& ctx, const SliceBlock& b, int i, int j, const VF (&rgba)[4])
{
  const int n = ctx.N;
  const std::size_t entry = static_cast<std::size_t>(i) * n + j;
  if (ctx.Data)
  {
    VF m[4] = { rgba[0], rgba[1], rgba[2], rgba[3] };
    Transpose(m);
    const std::size_t slice = static_cast<std::size_t>(n) * n * 4;
    float* out = ctx.Data + slice * b.First + entry * 4;
    for (int t = 0; t < b.Count; ++t)
    {
      std::memcpy(out + slice * t, &m[t], sizeof(VF));
    }
  }
  if (ctx.Chroma)
  {
    const VF a = rgba[3] * b.Valid;
    const auto visible = a > Splat(0.0f);
    // One division for the four lanes; the chroma is then within an ulp of
    // the quotient, and the weight is exact.
    const VF inv = visible ? Splat(1.0f) / (visible ? a : Splat(1.0f)) : Splat(0.0f);
    VF m[4] = { rgba[0] * inv, rgba[1] * inv, rgba[2] * inv, visible ? Splat(1.0f) : Splat(0.0f) };
    Transpose(m);
    float* line = ctx.Chroma + chroma::LineOffset(b.First, entry, n);
    for (int t = 0; t < kLanes; ++t)
    {
      StreamStore(line + 4 * t, m[t]);
    }
  }
}

// The diagonal, i = j: a constant scalar over the whole length, the same in
// both modes; its chroma is the entry's colour exactly, whatever the opacity.
void EmitDiagonal(const BuildContext& ctx, const SliceBlock& b)
{
  const int n = ctx.N;
  const TransferFunctionTable& tf = *ctx.TF;
  for (int i = 0; i < n; ++i)
  {
    const auto& c = tf.Color(i);
    const std::size_t entry = static_cast<std::size_t>(i) * n + i;
    if (ctx.Data)
    {
      // c alpha in double, as everywhere else in the table.
      VF m[4];
      for (int t = 0; t < kLanes; ++t)
      {
        const double alpha = -std::expm1(-tf.Extinction(i) * b.Length[t]);
        m[0][t] = static_cast<float>(c[0] * alpha);
        m[1][t] = static_cast<float>(c[1] * alpha);
        m[2][t] = static_cast<float>(c[2] * alpha);
        m[3][t] = static_cast<float>(alpha);
      }
      Transpose(m);
      const std::size_t slice = static_cast<std::size_t>(n) * n * 4;
      float* out = ctx.Data + slice * b.First + entry * 4;
      for (int t = 0; t < b.Count; ++t)
      {
        std::memcpy(out + slice * t, &m[t], sizeof(VF));
      }
    }
    if (ctx.Chroma)
    {
      VF m[4] = { Splat(static_cast<float>(c[0])) * b.Valid,
        Splat(static_cast<float>(c[1])) * b.Valid, Splat(static_cast<float>(c[2])) * b.Valid,
        b.Valid };
      Transpose(m);
      float* line = ctx.Chroma + chroma::LineOffset(b.First, entry, n);
      for (int t = 0; t < kLanes; ++t)
      {
        StreamStore(line + 4 * t, m[t]);
      }
    }
  }
}

// The elements of the block's slices for one d. Returns their number m.
int FillElements(const BuildContext& ctx, const SliceBlock& b, int d, ElementLanes* e)
{
  const TransferFunctionTable& tf = *ctx.TF;
  const int n = ctx.N;
  if (ctx.Settings->Integration == PreintegrationMode::PaperEq5)
  {
    double thickness[kLanes];
    for (int t = 0; t < kLanes; ++t)
    {
      thickness[t] = b.Length[t] / d;
    }
    for (int k = 0; k < n; ++k)
    {
      // Entry k with the paper's opacity correction, thickness L / d.
      const double tau = tf.Extinction(k);
      VF alpha, transmittance;
      for (int t = 0; t < kLanes; ++t)
      {
        const double depth = tau * thickness[t];
        const double tr = std::exp(-depth);
        // 1 - t loses the relative precision of thin entries; the series
        // (cheaper than expm1) is exact to 1e-16 there.
        alpha[t] = static_cast<float>(
          depth < 1e-3 ? depth * (1.0 - 0.5 * depth * (1.0 - depth * (1.0 / 3.0))) : 1.0 - tr);
        transmittance[t] = static_cast<float>(tr);
      }
      const auto& c = ctx.Colors[k];
      ElementLanes& x = e[k];
      for (int ch = 0; ch < 3; ++ch)
      {
        x.F[ch] = c[ch] * alpha;
        x.B[ch] = x.F[ch];
      }
      x.F[3] = alpha;
      x.B[3] = transmittance;
    }
    return n;
  }

  double lengths[kLanes];
  for (int t = 0; t < kLanes; ++t)
  {
    lengths[t] = b.Length[t] / d;
  }
#if APV_PREINTEGRATION_WIDE
  const ThicknessOf<VD> thickness = MakeThickness<VD>(lengths);
#else
  ThicknessOf<double> thickness[kLanes];
  for (int t = 0; t < kLanes; ++t)
  {
    thickness[t] = MakeThickness<double>(lengths + t);
  }
#endif
  for (int k = 0; k + 1 < n; ++k)
  {
    // Bin k = [k, k + 1] crossed in L / d, both directions.
    const BinConstants& bin = ctx.Bins[k];
    ElementLanes& x = e[k];
    if (bin.Mean == 0.0)
    {
      // Transparent bin, common in real transfer functions.
      for (int ch = 0; ch < 3; ++ch)
      {
        x.F[ch] = Splat(0.0f);
        x.B[ch] = Splat(0.0f);
      }
      x.F[3] = Splat(0.0f);
      x.B[3] = Splat(1.0f);
      continue;
    }
#if APV_PREINTEGRATION_WIDE
    const BinOpticsOf<VD> o = IntegrateBin<VD>(*ctx.Phi, *ctx.Series, bin, thickness);
    const VF alpha = __builtin_convertvector(o.Alpha, VF);
    const VF transmittance = __builtin_convertvector(o.Transmittance, VF);
    const VF forward = __builtin_convertvector(o.MomentForward, VF);
    const VF backward = __builtin_convertvector(o.MomentBackward, VF);
#else
    VF alpha, transmittance, forward, backward;
    for (int t = 0; t < kLanes; ++t)
    {
      const BinOpticsOf<double> o = IntegrateBin<double>(*ctx.Phi, *ctx.Series, bin, thickness[t]);
      alpha[t] = static_cast<float>(o.Alpha);
      transmittance[t] = static_cast<float>(o.Transmittance);
      forward[t] = static_cast<float>(o.MomentForward);
      backward[t] = static_cast<float>(o.MomentBackward);
    }
#endif
    // C = c_k (alpha - M) + c_(k+1) M forward, mirrored backward: two
    // non-negative weights, so float keeps the relative precision.
    const VF forwardNear = alpha - forward;
    const VF backwardNear = alpha - backward;
    const auto& c0 = ctx.Colors[k];
    const auto& c1 = ctx.Colors[k + 1];
    for (int ch = 0; ch < 3; ++ch)
    {
      x.F[ch] = c0[ch] * forwardNear + c1[ch] * forward;
      x.B[ch] = c1[ch] * backwardNear + c0[ch] * backward;
    }
    x.F[3] = alpha;
    x.B[3] = transmittance;
  }
  return n - 1;
}

// Every window of w = d + extra consecutive elements among the m in e, for
// the block's slices; window k gives entries (k, k + d) and (k + d, k).
void CompositeWindows(
  const BuildContext& ctx, const SliceBlock& b, Scratch& sc, int m, int d, int extra)
{
  const int w = d + extra;
  const ElementLanes* e = sc.Elements;
  ElementLanes* suffix = sc.Suffix;
  const VF zero = Splat(0.0f);
  const VF one = Splat(1.0f);

  // Suffix[k]: elements k .. end of k's block (blocks of w from 0), the
  // forward colour front to back, the backward one back to front. Block
  // resets are multiplications by 0 or 1 rather than branches, whose pattern
  // (period w) would mispredict for small w.
  VF f0 = zero, f1 = zero, f2 = zero, f3 = zero;
  VF b0 = zero, b1 = zero, b2 = zero, b3 = one;
  int counter = (m - 1) % w; // k - block start of k
  for (int k = m - 1; k >= 0; --k)
  {
    const ElementLanes& x = e[k];
    const VF xt = x.B[3];
    f0 = x.F[0] + xt * f0;
    f1 = x.F[1] + xt * f1;
    f2 = x.F[2] + xt * f2;
    f3 = x.F[3] + xt * f3;
    b0 = b0 + b3 * x.B[0];
    b1 = b1 + b3 * x.B[1];
    b2 = b2 + b3 * x.B[2];
    b3 = b3 * xt;
    ElementLanes& s = suffix[k];
    s.F[0] = f0;
    s.F[1] = f1;
    s.F[2] = f2;
    s.F[3] = f3;
    s.B[0] = b0;
    s.B[1] = b1;
    s.B[2] = b2;
    s.B[3] = b3;
    // At a block start the next element (k - 1) ends the previous block.
    const bool start = counter == 0;
    const VF keep = Splat(start ? 0.0f : 1.0f);
    f0 *= keep;
    f1 *= keep;
    f2 *= keep;
    f3 *= keep;
    b0 *= keep;
    b1 *= keep;
    b2 *= keep;
    b3 = b3 * keep + (one - keep);
    counter = start ? w - 1 : counter - 1;
  }

  // The prefix of x (elements from x's block start to x - 1, empty at a
  // block start) runs along; window k = x - w is Suffix[k] then the prefix
  // (forward), the prefix then Suffix[k] (backward). Colour of the backward
  // entry from the backward composition, opacity from the forward one.
  f0 = f1 = f2 = f3 = zero;
  b0 = b1 = b2 = zero;
  b3 = one;
  counter = 0; // x - block start of x
  for (int x = 1; x <= m; ++x)
  {
    const ElementLanes& y = e[x - 1];
    f0 = f0 + b3 * y.F[0];
    f1 = f1 + b3 * y.F[1];
    f2 = f2 + b3 * y.F[2];
    f3 = f3 + b3 * y.F[3];
    const VF yt = y.B[3];
    b0 = y.B[0] + yt * b0;
    b1 = y.B[1] + yt * b1;
    b2 = y.B[2] + yt * b2;
    b3 = yt * b3;
    ++counter;
    const bool start = counter == w;
    const VF keep = Splat(start ? 0.0f : 1.0f);
    f0 *= keep;
    f1 *= keep;
    f2 *= keep;
    f3 *= keep;
    b0 *= keep;
    b1 *= keep;
    b2 *= keep;
    b3 = b3 * keep + (one - keep);
    counter = start ? 0 : counter;
    if (x >= w)
    {
      const int k = x - w;
      const ElementLanes& s = suffix[k];
      const VF st = s.B[3];
      const VF forward[4] = { s.F[0] + st * f0, s.F[1] + st * f1, s.F[2] + st * f2,
        s.F[3] + st * f3 };
      const VF backward[4] = { b0 + b3 * s.B[0], b1 + b3 * s.B[1], b2 + b3 * s.B[2], forward[3] };
      EmitEntry(ctx, b, k, k + d, forward);
      EmitEntry(ctx, b, k + d, k, backward);
    }
  }
}

// Work item: block `block` of slices, d in [dBegin, dEnd); the item that
// starts at d = 1 also writes the diagonal.
void BuildItem(const BuildContext& ctx, Scratch& sc, int block, int dBegin, int dEnd)
{
  const SliceBlock b = MakeSliceBlock(ctx, block);
  if (dBegin == 1)
  {
    EmitDiagonal(ctx, b);
  }
  const int extra = ctx.Settings->Integration == PreintegrationMode::PaperEq5 ? 1 : 0;
  for (int d = dBegin; d < dEnd; ++d)
  {
    const int m = FillElements(ctx, b, d, sc.Elements);
    CompositeWindows(ctx, b, sc, m, d, extra);
  }
  StoreFence();
}

} // namespace

std::size_t ScratchBytes(int n)
{
  return (2 * sizeof(ElementLanes) + sizeof(BinConstants) + sizeof(std::array<float, 4>)) *
    static_cast<std::size_t>(n);
}

void BuildItems(const preintegration::KernelJob& job, std::atomic<int>& next, void* scratch)
{
  const TransferFunctionTable& tf = *job.TF;
  const int n = job.N;
  Scratch sc = ScratchAt(scratch, n);
  for (int k = 0; k + 1 < n; ++k)
  {
    sc.Bins[k] = MakeBinConstants(tf.Extinction(k), tf.Extinction(k + 1));
  }
  for (int k = 0; k < n; ++k)
  {
    const auto& c = tf.Color(k);
    sc.Colors[k] = { static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2]),
      0.0f };
  }
  const BuildContext ctx{ job.TF, job.Settings, &GetPhiTable(), &GetSeriesCoefficients(), sc.Bins,
    sc.Colors, n, job.Q, job.Data, job.Chroma };
  const int dRanges = preintegration::RangesOfD(n);
  for (int item = next.fetch_add(1); item < job.Items; item = next.fetch_add(1))
  {
    const int block = item / dRanges;
    const int dBegin = 1 + (item % dRanges) * preintegration::ItemD;
    BuildItem(ctx, sc, block, dBegin, std::min(n, dBegin + preintegration::ItemD));
  }
}

} // namespace APV_PREINTEGRATION_KERNEL
} // namespace apv
