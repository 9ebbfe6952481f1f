// SPDX-License-Identifier: BSD-3-Clause
#include "PreintegrationTable.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <limits>
#include <new>
#include <stdexcept>
#include <thread>
#include <vector>

#if defined(__SSE2__) || defined(_M_X64)
#include <emmintrin.h>
#endif

namespace apv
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

private:
  std::vector<double> V;
};

const PhiTable& GetPhiTable()
{
  static const PhiTable table;
  return table;
}

// K(x, kappa) and K(x, -kappa) for x / (2 sqrt|kappa|) > 16, from the
// asymptotic series sum_m (-1)^m (2m)!/m! z^m / x with z = kappa / x^2,
// |z| < 1/1024; seven terms leave less than 2e-14. invX = 1 / x.
inline void KAsymptotic(double invX, double kappa, double& kPlus, double& kMinus)
{
  const double z = kappa * invX * invX;
  const double z2 = z * z;
  const double even = 1.0 + z2 * (12.0 + z2 * (1680.0 + z2 * 665280.0));
  const double odd = z * (2.0 + z2 * (120.0 + z2 * 30240.0));
  kPlus = invX * (even - odd);
  kMinus = invX * (even + odd);
}

// K(x, kappa) and K(x, -kappa) from the Phi table, y = x / (2 s) <= 16.
inline void KTable(
  const PhiTable& phi, double y, double invS, bool positive, double& kPlus, double& kMinus)
{
  double erfcxTerm, dawsonTerm;
  phi.Eval(y, erfcxTerm, dawsonTerm);
  kPlus = (positive ? erfcxTerm : dawsonTerm) * invS;
  kMinus = (positive ? dawsonTerm : erfcxTerm) * invS;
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

// M = sum_j x^j Q_j(kappa), Horner in both (short dependency chains).
inline double SeriesMoment(const SeriesCoefficients& sc, double x, double kappa)
{
  double m = 0.0;
  for (int j = SeriesOrder; j >= 0; --j)
  {
    double qj = 0.0;
    for (int k = SeriesOrder - j; k >= 0; --k)
    {
      qj = qj * kappa + sc.Q[j][k];
    }
    m = m * x + qj;
  }
  return m;
}

struct BinOptics
{
  double Alpha;
  double Transmittance;
  double MomentForward;  // M travelling from k to k + 1
  double MomentBackward; // M travelling from k + 1 to k
};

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

// The thickness l and what IntegrateBin needs of it, once per (slice, d).
struct Thickness
{
  Thickness() = default;
  explicit Thickness(double l)
    : L(l)
    , InvL(1.0 / l)
    , RootL(std::sqrt(l))
    , InvRootL(1.0 / std::sqrt(l))
  {
  }
  double L = 0.0, InvL = 0.0, RootL = 0.0, InvRootL = 0.0;
};

inline BinOptics IntegrateBin(
  const PhiTable& phi, const SeriesCoefficients& sc, const BinConstants& bin, const Thickness& th)
{
  BinOptics o;
  const double total = th.L * bin.Mean;
  const double kappa = th.L * bin.HalfDelta;
  if (total < SeriesLimit)
  {
    if (total == 0.0)
    {
      // Transparent bin; common in real transfer functions.
      return { 0.0, 1.0, 0.0, 0.0 };
    }
    // alpha = 1 - exp(-Y) by its own series (1 - exp(-Y) would lose the
    // relative precision the improved mode's chroma needs); 8 terms leave
    // 1e-20 at the limit.
    constexpr double c[8] = { 1.0, -1.0 / 2, 1.0 / 6, -1.0 / 24, 1.0 / 120, -1.0 / 720, 1.0 / 5040,
      -1.0 / 40320 };
    double alpha = c[7];
    for (int p = 6; p >= 0; --p)
    {
      alpha = alpha * total + c[p];
    }
    o.Alpha = alpha * total;
    o.Transmittance = 1.0 - o.Alpha;
    // Backward: a and b swap, kappa changes sign.
    o.MomentForward = SeriesMoment(sc, th.L * bin.Tau0, kappa);
    o.MomentBackward = SeriesMoment(sc, th.L * bin.Tau1, -kappa);
    return o;
  }

  const double t = std::exp(-total);
  o.Transmittance = t;
  o.Alpha = 1.0 - t;
  double kaPlus, kaMinus, kbPlus, kbMinus;
  const double invS = th.InvRootL * bin.InvRootH;
  const bool positive = kappa > 0.0;
  const double ya = th.RootL * bin.Y0;
  const double yb = th.RootL * bin.Y1;
  if (ya > 16.0)
  {
    KAsymptotic(th.InvL * bin.InvTau0, kappa, kaPlus, kaMinus);
  }
  else
  {
    KTable(phi, ya, invS, positive, kaPlus, kaMinus);
  }
  if (yb > 16.0)
  {
    KAsymptotic(th.InvL * bin.InvTau1, kappa, kbPlus, kbMinus);
  }
  else
  {
    KTable(phi, yb, invS, positive, kbPlus, kbMinus);
  }
  // 0 <= M <= alpha; the clamp only removes rounding noise.
  o.MomentForward = std::min(std::max((kaPlus - t * kbPlus) - t, 0.0), o.Alpha);
  o.MomentBackward = std::min(std::max((kbMinus - t * kaMinus) - t, 0.0), o.Alpha);
  return o;
}

// ---------------------------------------------------------------------------
// Windows of w consecutive elements by block suffixes and prefixes.
// Element e: forward colour (front to back in increasing index), backward
// colour (decreasing index), both premultiplied, which differ when colour
// varies within the element; opacity A and transmittance T, kept apart so
// both keep their relative precision (A for the chroma of thin entries, T
// for opaque ones).
// ---------------------------------------------------------------------------
struct Element
{
  float FA[4]; // forward colour, opacity
  float BT[4]; // backward colour, transmittance
};

// Four float lanes, SSE where available (every x86-64), plain otherwise; the
// compositing below is written once on top of it.
#if defined(__SSE2__) || defined(_M_X64)
struct F4
{
  __m128 V;
};
inline F4 Load(const float* p)
{
  return { _mm_loadu_ps(p) };
}
inline void Store(float* p, F4 a)
{
  _mm_storeu_ps(p, a.V);
}
inline F4 Set(float x, float y, float z, float w)
{
  return { _mm_setr_ps(x, y, z, w) };
}
inline F4 operator+(F4 a, F4 b)
{
  return { _mm_add_ps(a.V, b.V) };
}
inline F4 operator*(F4 a, F4 b)
{
  return { _mm_mul_ps(a.V, b.V) };
}
inline F4 Lane3(F4 a) // lane 3 in all lanes
{
  return { _mm_shuffle_ps(a.V, a.V, _MM_SHUFFLE(3, 3, 3, 3)) };
}
inline F4 Splat(float x)
{
  return { _mm_set1_ps(x) };
}
// (r/a, g/a, b/a, 1) for an entry (r, g, b, a) with a > 0, else 0.
inline F4 ChromaOf(F4 e)
{
  const __m128 a = _mm_shuffle_ps(e.V, e.V, _MM_SHUFFLE(3, 3, 3, 3));
  const __m128 ok = _mm_cmpgt_ps(a, _mm_setzero_ps());
  return { _mm_and_ps(
    ok, _mm_div_ps(e.V, _mm_or_ps(_mm_and_ps(ok, a), _mm_andnot_ps(ok, _mm_set1_ps(1.0f))))) };
}
// Non-temporal store of 16 bytes (p aligned to 16).
inline void StreamStore(float* p, F4 a)
{
  _mm_stream_ps(p, a.V);
}
#else
struct F4
{
  float V[4];
};
inline F4 Load(const float* p)
{
  return { { p[0], p[1], p[2], p[3] } };
}
inline void Store(float* p, F4 a)
{
  for (int c = 0; c < 4; ++c)
  {
    p[c] = a.V[c];
  }
}
inline F4 Set(float x, float y, float z, float w)
{
  return { { x, y, z, w } };
}
inline F4 operator+(F4 a, F4 b)
{
  return { { a.V[0] + b.V[0], a.V[1] + b.V[1], a.V[2] + b.V[2], a.V[3] + b.V[3] } };
}
inline F4 operator*(F4 a, F4 b)
{
  return { { a.V[0] * b.V[0], a.V[1] * b.V[1], a.V[2] * b.V[2], a.V[3] * b.V[3] } };
}
inline F4 Lane3(F4 a)
{
  return { { a.V[3], a.V[3], a.V[3], a.V[3] } };
}
inline F4 Splat(float x)
{
  return { { x, x, x, x } };
}
inline F4 ChromaOf(F4 e)
{
  const float a = e.V[3];
  if (!(a > 0.0f))
  {
    return { { 0.0f, 0.0f, 0.0f, 0.0f } };
  }
  return { { e.V[0] / a, e.V[1] / a, e.V[2] / a, a / a } };
}
inline void StreamStore(float* p, F4 a)
{
  Store(p, a);
}
#endif

// Windows are computed and written Batch values of d at a time. Computing:
// the batch's recurrences interleave (see CompositeWindows). Writing: the
// entries (i, i + d) of consecutive d are adjacent in row i, and so are the
// entries (i, i - d); buffered by row, each row's Batch entries go out as one
// contiguous run instead of one cache line per entry along a diagonal.
constexpr int Batch = 4;

struct Scratch
{
  Scratch(int n, bool chroma)
    : N(n)
    , Elements(static_cast<std::size_t>(Batch) * n)
    , Suffix(static_cast<std::size_t>(Batch) * n)
    , Forward(static_cast<std::size_t>(Batch) * n)
    , Backward(static_cast<std::size_t>(Batch) * n)
    , Staging(static_cast<std::size_t>(n) * n * 4 * (chroma ? 4 : 1))
    , ChromaRows(chroma ? static_cast<std::size_t>(n) * 16 : 0)
  {
  }
  Element* ElementsOf(int slot)
  {
    return this->Elements.data() + static_cast<std::size_t>(slot) * N;
  }
  int N;
  // Elements[slot * n + k], Suffix likewise.
  std::vector<Element> Elements;
  std::vector<Element> Suffix;
  // Forward[i * Batch + slot]: entry (i, i + d0 + slot).
  std::vector<RGBA> Forward;
  // Backward[i * Batch + Batch - 1 - slot]: entry (i, i - d0 - slot), so
  // that memory order is column order.
  std::vector<RGBA> Backward;
  // The slice being built: it stays in this core's cache while the windows
  // are scattered into it, and goes to the table in one streaming copy.
  // With the chroma table (improved mode), the 4 slices of a chroma block,
  // one after the other.
  std::vector<float> Staging;
  // One row of chroma per slot of a block (FillChroma).
  std::vector<float> ChromaRows;
};

// For every slot of the batch (d = d0 + slot, window length w = d + extra,
// extra = 1 in paper mode, 0 in accurate mode), composites every window of w
// consecutive elements among the first m; window k covers the entries from
// index k to k + d. The slots' recurrences are independent and run
// interleaved, which hides the latency of each one's dependency chain; Count
// is a template parameter so that they stay in registers. Block resets are
// multiplications by 0 or 1 rather than branches, whose pattern (period w
// per slot) would mispredict for small w.
template <int Count>
void CompositeWindows(Scratch& sc, int m, int d0, int extra)
{
  const int n = sc.N;
  // Composition of (colour, opacity | colour, transmittance) lane-wise:
  // front-to-back "over" for FA, back-to-front for the colours of BT, and
  // the product for its transmittance lane.
  const F4 colourLanes = Set(1.0f, 1.0f, 1.0f, 0.0f);
  const F4 alphaLane = Set(0.0f, 0.0f, 0.0f, 1.0f);
  const F4 emptyFA = Set(0.0f, 0.0f, 0.0f, 0.0f);
  const F4 emptyBT = alphaLane;
  int w[Count];
  F4 fa[Count], bt[Count];
  int counter[Count];
  const Element* e[Count];
  Element* suffix[Count];
  for (int s = 0; s < Count; ++s)
  {
    w[s] = d0 + s + extra;
    e[s] = sc.Elements.data() + static_cast<std::size_t>(s) * n;
    suffix[s] = sc.Suffix.data() + static_cast<std::size_t>(s) * n;
  }

  // Suffix[k]: elements k .. end of k's block (blocks of w), the forward
  // colour front to back, the backward one back to front.
  for (int s = 0; s < Count; ++s)
  {
    fa[s] = emptyFA;
    bt[s] = emptyBT;
    counter[s] = (m - 1) % w[s]; // k - block start of k
  }
  for (int k = m - 1; k >= 0; --k)
  {
    for (int s = 0; s < Count; ++s)
    {
      const F4 xfa = Load(e[s][k].FA);
      const F4 xbt = Load(e[s][k].BT);
      fa[s] = xfa + Lane3(xbt) * fa[s];
      bt[s] = colourLanes * bt[s] + Lane3(bt[s]) * xbt;
      Store(suffix[s][k].FA, fa[s]);
      Store(suffix[s][k].BT, bt[s]);
      // At a block start the next element (k - 1) ends the previous block.
      const bool start = counter[s] == 0;
      const F4 keep = Splat(start ? 0.0f : 1.0f);
      fa[s] = keep * fa[s];
      bt[s] = keep * bt[s] + Splat(start ? 1.0f : 0.0f) * emptyBT;
      counter[s] = start ? w[s] - 1 : counter[s] - 1;
    }
  }

  // The prefix of x (elements from x's block start to x - 1, empty at a
  // block start) runs along; window k = x - w is Suffix[k] then the prefix
  // (forward), the prefix then Suffix[k] (backward).
  for (int s = 0; s < Count; ++s)
  {
    fa[s] = emptyFA;
    bt[s] = emptyBT;
    counter[s] = 0; // x - block start of x
  }
  for (int x = 1; x <= m; ++x)
  {
    for (int s = 0; s < Count; ++s)
    {
      ++counter[s];
      const bool start = counter[s] == w[s];
      const F4 yfa = Load(e[s][x - 1].FA);
      const F4 ybt = Load(e[s][x - 1].BT);
      const F4 keep = Splat(start ? 0.0f : 1.0f);
      fa[s] = keep * (fa[s] + Lane3(bt[s]) * yfa);
      bt[s] =
        keep * (colourLanes * ybt + Lane3(ybt) * bt[s]) + Splat(start ? 1.0f : 0.0f) * emptyBT;
      counter[s] = start ? 0 : counter[s];
      if (x >= w[s])
      {
        const int k = x - w[s];
        const int d = d0 + s;
        const F4 sfa = Load(suffix[s][k].FA);
        const F4 sbt = Load(suffix[s][k].BT);
        const F4 fwd = sfa + Lane3(sbt) * fa[s];
        // Colour from the backward composition, opacity from the forward one.
        const F4 bwd = colourLanes * (bt[s] + Lane3(bt[s]) * sbt) + alphaLane * fwd;
        Store(sc.Forward[static_cast<std::size_t>(k) * Batch + s].data(), fwd);
        Store(sc.Backward[static_cast<std::size_t>(k + d) * Batch + (Batch - 1 - s)].data(), bwd);
      }
    }
  }
}

void CompositeWindows(Scratch& sc, int m, int d0, int count, int extra)
{
  switch (count)
  {
    case 1:
      CompositeWindows<1>(sc, m, d0, extra);
      break;
    case 2:
      CompositeWindows<2>(sc, m, d0, extra);
      break;
    case 3:
      CompositeWindows<3>(sc, m, d0, extra);
      break;
    default:
      CompositeWindows<Batch>(sc, m, d0, extra);
  }
}

inline void CopyEntries(float* out, const RGBA* in, int count)
{
  // At most Batch entries: a plain loop beats a memcpy call at this size.
  for (int s = 0; s < count; ++s)
  {
    for (int c = 0; c < 4; ++c)
    {
      out[4 * s + c] = in[s][c];
    }
  }
}

// Writes batch slots 0 .. count-1, holding d = d0 .. d0+count-1, to the slice.
void FlushBatch(const Scratch& sc, int d0, int count, int n, float* slice)
{
  for (int i = 0; i < n; ++i)
  {
    float* row = slice + static_cast<std::size_t>(i) * n * 4;
    // (i, i + d0 + slot) for the slots with i + d0 + slot < n.
    const int forward = std::min(count, n - i - d0);
    if (forward > 0)
    {
      CopyEntries(row + static_cast<std::size_t>(i + d0) * 4,
        sc.Forward.data() + static_cast<std::size_t>(i) * Batch, forward);
    }
    // (i, i - d0 - slot) for the slots with i - d0 - slot >= 0, stored at
    // Batch - 1 - slot.
    const int backward = std::min(count, i - d0 + 1);
    if (backward > 0)
    {
      CopyEntries(row + static_cast<std::size_t>(i - d0 - (backward - 1)) * 4,
        sc.Backward.data() + static_cast<std::size_t>(i) * Batch + (Batch - backward), backward);
    }
  }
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
  float* Data;
  float* Chroma; // null unless the improved mode
};

void FillSlice(const BuildContext& ctx, Scratch& sc, int r, float* slice)
{
  const TransferFunctionTable& tf = *ctx.TF;
  const int n = ctx.N;
  const double length = ctx.Settings->Quantizer.SliceDepth(r) * ctx.Settings->NormalisationLength;

  // i = j: a constant scalar over the whole length, the same in both modes.
  for (int i = 0; i < n; ++i)
  {
    const double alpha = -std::expm1(-tf.Extinction(i) * length);
    const auto& c = tf.Color(i);
    float* out = slice + (static_cast<std::size_t>(i) * n + i) * 4;
    out[0] = static_cast<float>(c[0] * alpha);
    out[1] = static_cast<float>(c[1] * alpha);
    out[2] = static_cast<float>(c[2] * alpha);
    out[3] = static_cast<float>(alpha);
  }

  const bool paper = ctx.Settings->Integration == PreintegrationMode::PaperEq5;
  const F4 alphaLane = Set(0.0f, 0.0f, 0.0f, 1.0f);
  for (int d0 = 1; d0 < n; d0 += Batch)
  {
    const int count = std::min(Batch, n - d0);
    Element* e[Batch];
    for (int s = 0; s < count; ++s)
    {
      e[s] = sc.ElementsOf(s);
    }
    // The batch's d (thickness L / d) innermost: neighbouring d take the same
    // branches for a bin, so the branches predict well even on irregular
    // transfer functions.
    if (paper)
    {
      double thickness[Batch];
      for (int s = 0; s < count; ++s)
      {
        thickness[s] = length / (d0 + s);
      }
      for (int k = 0; k < n; ++k)
      {
        // Entry k with the paper's opacity correction, thickness L / d.
        const double tau = tf.Extinction(k);
        const F4 colour = Load(ctx.Colors[k].data());
        for (int s = 0; s < count; ++s)
        {
          const double depth = tau * thickness[s];
          const double t = std::exp(-depth);
          // 1 - t loses the relative precision of thin entries; the series
          // (cheaper than expm1) is exact to 1e-16 there.
          const double alpha =
            depth < 1e-3 ? depth * (1.0 - 0.5 * depth * (1.0 - depth * (1.0 / 3.0))) : 1.0 - t;
          const F4 a = Splat(static_cast<float>(alpha));
          Store(e[s][k].FA, (colour + alphaLane) * a);
          Store(e[s][k].BT, colour * a + alphaLane * Splat(static_cast<float>(t)));
        }
      }
    }
    else
    {
      Thickness thickness[Batch];
      for (int s = 0; s < count; ++s)
      {
        thickness[s] = Thickness(length / (d0 + s));
      }
      for (int k = 0; k + 1 < n; ++k)
      {
        // Bin k = [k, k + 1] crossed in L / d, both directions.
        const BinConstants& bin = ctx.Bins[k];
        const F4 c0 = Load(ctx.Colors[k].data());
        const F4 c1 = Load(ctx.Colors[k + 1].data());
        for (int s = 0; s < count; ++s)
        {
          const BinOptics o = IntegrateBin(*ctx.Phi, *ctx.Series, bin, thickness[s]);
          // C = c_k (alpha - M) + c_(k+1) M forward, mirrored backward: two
          // non-negative weights, so float keeps the relative precision.
          const F4 forward = c0 * Splat(static_cast<float>(o.Alpha - o.MomentForward)) +
            c1 * Splat(static_cast<float>(o.MomentForward));
          const F4 backward = c1 * Splat(static_cast<float>(o.Alpha - o.MomentBackward)) +
            c0 * Splat(static_cast<float>(o.MomentBackward));
          Store(e[s][k].FA, forward + alphaLane * Splat(static_cast<float>(o.Alpha)));
          Store(e[s][k].BT, backward + alphaLane * Splat(static_cast<float>(o.Transmittance)));
        }
      }
    }
    // Paper: windows of d + 1 entries among n; accurate: d bins among n - 1.
    CompositeWindows(sc, paper ? n : n - 1, d0, count, paper ? 1 : 0);
    FlushBatch(sc, d0, count, n, slice);
  }
}

// Copies a built slice to the table. Non-temporal stores where available:
// the table is larger than the caches and not read back by the build, so
// this skips reading every destination line from memory before writing it.
void StreamCopy(float* dst, const float* src, std::size_t count)
{
#if defined(__SSE2__) || defined(_M_X64)
  if (reinterpret_cast<std::uintptr_t>(dst) % 16 == 0)
  {
    std::size_t k = 0;
    for (; k + 4 <= count; k += 4)
    {
      _mm_stream_ps(dst + k, _mm_loadu_ps(src + k));
    }
    for (; k < count; ++k)
    {
      dst[k] = src[k];
    }
    _mm_sfence();
    return;
  }
#endif
  std::memcpy(dst, src, count * sizeof(float));
}

// Slice r into staging slot `slot`, then to the table.
void BuildSlice(const BuildContext& ctx, Scratch& sc, int r, int slot = 0)
{
  const std::size_t count = static_cast<std::size_t>(ctx.N) * ctx.N * 4;
  float* slice = sc.Staging.data() + count * slot;
  FillSlice(ctx, sc, r, slice);
  StreamCopy(ctx.Data + count * r, slice, count);
}

constexpr int kChromaBlock = 4;

// The chroma of `count` consecutive entries (r, g, b, a) of `in` to `out`:
// (r, g, b) / a and weight 1, or (0, 0, 0, 0) for a transparent entry. With
// SSE, one division gives the reciprocal opacities of four entries (the
// chroma is then within an ulp of the quotient); the weight is exact.
void ChromaRow(const float* in, int count, float* out)
{
  int j = 0;
#if defined(__SSE2__) || defined(_M_X64)
  const __m128 one = _mm_set1_ps(1.0f);
  const __m128 rgb = _mm_castsi128_ps(_mm_setr_epi32(-1, -1, -1, 0));
  for (; j + 4 <= count; j += 4)
  {
    const __m128 e0 = _mm_loadu_ps(in + 4 * j);
    const __m128 e1 = _mm_loadu_ps(in + 4 * j + 4);
    const __m128 e2 = _mm_loadu_ps(in + 4 * j + 8);
    const __m128 e3 = _mm_loadu_ps(in + 4 * j + 12);
    const __m128 a = _mm_movehl_ps(_mm_unpackhi_ps(e2, e3), _mm_unpackhi_ps(e0, e1)); // a0 a1 a2 a3
    const __m128 ok = _mm_cmpgt_ps(a, _mm_setzero_ps());
    const __m128 inv =
      _mm_and_ps(ok, _mm_div_ps(one, _mm_or_ps(_mm_and_ps(ok, a), _mm_andnot_ps(ok, one))));
    const __m128 w = _mm_and_ps(ok, one);
    const __m128 e[4] = { e0, e1, e2, e3 };
    const __m128 invs[4] = { _mm_shuffle_ps(inv, inv, _MM_SHUFFLE(0, 0, 0, 0)),
      _mm_shuffle_ps(inv, inv, _MM_SHUFFLE(1, 1, 1, 1)),
      _mm_shuffle_ps(inv, inv, _MM_SHUFFLE(2, 2, 2, 2)),
      _mm_shuffle_ps(inv, inv, _MM_SHUFFLE(3, 3, 3, 3)) };
    const __m128 ws[4] = { _mm_shuffle_ps(w, w, _MM_SHUFFLE(0, 0, 0, 0)),
      _mm_shuffle_ps(w, w, _MM_SHUFFLE(1, 1, 1, 1)), _mm_shuffle_ps(w, w, _MM_SHUFFLE(2, 2, 2, 2)),
      _mm_shuffle_ps(w, w, _MM_SHUFFLE(3, 3, 3, 3)) };
    for (int q = 0; q < 4; ++q)
    {
      _mm_storeu_ps(out + 4 * (j + q),
        _mm_or_ps(_mm_and_ps(rgb, _mm_mul_ps(e[q], invs[q])), _mm_andnot_ps(rgb, ws[q])));
    }
  }
#endif
  for (; j < count; ++j)
  {
    Store(out + 4 * j, ChromaOf(Load(in + 4 * j)));
  }
}

// The chroma block of the `count` slices in the staging slots, streamed to
// `out`: per entry and slot the chroma and weight (ChromaRow), the colour
// itself (weight 1) on the diagonal, (0, 0, 0, 0) for the slots past the
// last slice. Row by row: the row's chroma of every slot in a small buffer
// (in L1), then each 64-byte line of the block written once.
void FillChroma(const BuildContext& ctx, Scratch& sc, int count, float* out)
{
  const int n = ctx.N;
  const std::size_t stride = static_cast<std::size_t>(n) * n * 4;
  const float* in = sc.Staging.data();
  float* rows = sc.ChromaRows.data(); // [slot][j][rgbw]
  std::fill(rows, rows + static_cast<std::size_t>(kChromaBlock) * n * 4, 0.0f);
  for (int i = 0; i < n; ++i)
  {
    const std::size_t row = static_cast<std::size_t>(i) * n;
    for (int slot = 0; slot < count; ++slot)
    {
      float* r = rows + static_cast<std::size_t>(slot) * n * 4;
      ChromaRow(in + stride * slot + 4 * row, n, r);
      Store(r + 4 * i, Set(ctx.Colors[i][0], ctx.Colors[i][1], ctx.Colors[i][2], 1.0f));
    }
    float* line = out + 16 * row;
    for (int j = 0; j < n; ++j)
    {
      for (int slot = 0; slot < kChromaBlock; ++slot)
      {
        StreamStore(
          line + 16 * j + 4 * slot, Load(rows + (static_cast<std::size_t>(slot) * n + j) * 4));
      }
    }
  }
}

// Slices 4 b .. 4 b + 3 (those that exist) and their chroma block.
void BuildBlock(const BuildContext& ctx, Scratch& sc, int b)
{
  const int r0 = kChromaBlock * b;
  const int r1 = std::min(ctx.Q, r0 + kChromaBlock);
  for (int r = r0; r < r1; ++r)
  {
    BuildSlice(ctx, sc, r, r - r0);
  }
  FillChroma(ctx, sc, r1 - r0, ctx.Chroma + static_cast<std::size_t>(ctx.N) * ctx.N * 16 * b);
#if defined(__SSE2__) || defined(_M_X64)
  _mm_sfence();
#endif
}

} // namespace

void PreintegrationTable::AlignedDelete::operator()(float* p) const
{
  ::operator delete[](p, std::align_val_t(64));
}

void PreintegrationTable::Build(
  const TransferFunctionTable& tf, const PreintegrationSettings& settings, int numThreads)
{
  if (tf.Size() < 2)
  {
    throw std::invalid_argument("PreintegrationTable::Build: empty transfer function");
  }
  if (!std::isfinite(settings.NormalisationLength) || !(settings.NormalisationLength > 0.0))
  {
    throw std::invalid_argument(
      "PreintegrationTable::Build: NormalisationLength must be finite and > 0");
  }
  const int n = tf.Size();
  const int q = settings.Quantizer.GetNumberOfSlices();
  const std::size_t size = static_cast<std::size_t>(q) * n * n * 4;
  if (size != this->Size || !this->Data)
  {
    this->Data.reset(); // free first: two full tables need not coexist
    this->Data.reset(new float[size]);
    this->Size = size;
  }
  const bool improved = settings.Quantizer.GetMode() == DepthQuantizerMode::Improved;
  static_assert(kChromaBlock == ChromaBlock, "one chroma block layout");
  const int blocks = (q + ChromaBlock - 1) / ChromaBlock;
  const std::size_t chromaSize =
    improved ? static_cast<std::size_t>(blocks) * n * n * ChromaBlock * 4 : 0;
  if (chromaSize != this->ChromaSize)
  {
    this->Chroma.reset();
    this->ChromaSize = 0;
    if (chromaSize > 0)
    {
      this->Chroma.reset(
        static_cast<float*>(::operator new[](chromaSize * sizeof(float), std::align_val_t(64))));
      this->ChromaSize = chromaSize;
    }
  }
  // Recorded before filling: should a thread fail the table is unusable anyway.
  this->TF = tf;
  this->Settings = settings;
  this->InvNormalisationLength = 1.0 / settings.NormalisationLength;
  this->N = n;
  this->Q = q;

  if (numThreads <= 0)
  {
    numThreads = static_cast<int>(std::thread::hardware_concurrency());
  }
  numThreads = std::max(1, std::min(numThreads, improved ? blocks : q));

  std::vector<BinConstants> bins(n - 1);
  for (int k = 0; k + 1 < n; ++k)
  {
    bins[k] = MakeBinConstants(tf.Extinction(k), tf.Extinction(k + 1));
  }
  std::vector<std::array<float, 4>> colors(n);
  for (int k = 0; k < n; ++k)
  {
    const auto& c = tf.Color(k);
    colors[k] = { static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2]),
      0.0f };
  }
  BuildContext ctx{ &this->TF, &this->Settings, &GetPhiTable(), &GetSeriesCoefficients(),
    bins.data(), colors.data(), n, q, this->Data.get(), this->Chroma.get() };
  // Scratch allocated here so that no allocation can throw inside a thread.
  std::vector<Scratch> scratch;
  scratch.reserve(numThreads);
  for (int t = 0; t < numThreads; ++t)
  {
    scratch.emplace_back(n, improved);
  }
  // Slices handed out one at a time. The paper gives each process a
  // contiguous range so that one MPI_Bcast per process shares it; threads
  // share the table anyway, and thick slices (more closed-form bins) cost
  // more than thin ones (more series bins), so dynamic hand-out balances.
  // The improved mode hands out blocks of ChromaBlock slices, which also
  // give one block of the chroma table.
  std::atomic<int> next{ 0 };
  const int items = improved ? blocks : q;
  auto work = [&ctx, &scratch, &next, items, improved](int t)
  {
    for (int k = next.fetch_add(1); k < items; k = next.fetch_add(1))
    {
      if (improved)
      {
        BuildBlock(ctx, scratch[t], k);
      }
      else
      {
        BuildSlice(ctx, scratch[t], k);
      }
    }
  };
  std::vector<std::thread> threads;
  threads.reserve(numThreads - 1);
  try
  {
    for (int t = 1; t < numThreads; ++t)
    {
      threads.emplace_back(work, t);
    }
  }
  catch (...)
  {
    // Could not start a thread: finish what started, then report.
    for (auto& th : threads)
    {
      th.join();
    }
    this->Data.reset();
    this->Size = 0;
    this->Chroma.reset();
    this->ChromaSize = 0;
    throw;
  }
  work(0);
  for (auto& th : threads)
  {
    th.join();
  }
}

} // namespace apv
