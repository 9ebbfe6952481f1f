// SPDX-License-Identifier: BSD-3-Clause
// Tests of PatchSampler.h. The references (clipping, cell crossings, the
// trilinear field) are computed independently here, in long double.
#include "PatchSampler.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <initializer_list>
#include <iostream>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace
{

using apv::AdaptiveTolerances;
using apv::IndexRay;
using apv::PatchView;
using apv::Sample;
using apv::SampleList;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kPi = std::acos(-1.0);

// ---------------------------------------------------------------------------
// Grids and the reference field

template <typename T>
struct Grid
{
  std::array<int, 3> Cells{};
  std::array<std::ptrdiff_t, 3> Strides{};
  std::vector<T> Data;

  PatchView<T> View() const
  {
    return PatchView<T>{ this->Data.data(), this->Strides, this->Cells };
  }
  std::ptrdiff_t Index(int i, int j, int k) const
  {
    return i * this->Strides[0] + j * this->Strides[1] + k * this->Strides[2];
  }
  T& At(int i, int j, int k) { return this->Data[this->Index(i, j, k)]; }
  double Value(int i, int j, int k) const
  {
    return static_cast<double>(this->Data[this->Index(i, j, k)]);
  }
};

// The same grid with double values (same layout), to compare the sampler's
// float and double instantiations.
Grid<double> AsDouble(const Grid<float>& g)
{
  Grid<double> d;
  d.Cells = g.Cells;
  d.Strides = g.Strides;
  d.Data.assign(g.Data.begin(), g.Data.end());
  return d;
}

// Point (i, j, k) gets f(i, j, k). x fastest by default, z fastest on request
// (the sampler must only rely on the strides).
template <typename T, typename F>
Grid<T> MakeGrid(std::array<int, 3> cells, F f, bool zFastest = false)
{
  Grid<T> g;
  g.Cells = cells;
  const std::ptrdiff_t n0 = cells[0] + 1, n1 = cells[1] + 1, n2 = cells[2] + 1;
  g.Strides = zFastest ? std::array<std::ptrdiff_t, 3>{ n1 * n2, n2, 1 }
                       : std::array<std::ptrdiff_t, 3>{ 1, n0, n0 * n1 };
  g.Data.resize(static_cast<std::size_t>(n0 * n1 * n2));
  for (int k = 0; k < n2; ++k)
  {
    for (int j = 0; j < n1; ++j)
    {
      for (int i = 0; i < n0; ++i)
      {
        g.At(i, j, k) = static_cast<T>(f(i, j, k));
      }
    }
  }
  return g;
}

template <typename T>
void ValueRange(const Grid<T>& g, double& lo, double& hi)
{
  lo = kInf;
  hi = -kInf;
  for (T v : g.Data)
  {
    const double d = static_cast<double>(v);
    if (std::isfinite(d))
    {
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
  }
}

// The Marschner-Lobb test signal on [-1,1]^3, sampled at n^3 points.
double MarschnerLobb(double x, double y, double z)
{
  const double fM = 6.0, alpha = 0.25;
  const double r = std::sqrt(x * x + y * y);
  const double rhoR = std::cos(2.0 * kPi * fM * std::cos(kPi * r / 2.0));
  return (1.0 - std::sin(kPi * z / 2.0) + alpha * (1.0 + rhoR)) / (2.0 * (1.0 + alpha));
}

Grid<double> MarschnerLobbGrid(int n)
{
  const double h = 2.0 / (n - 1);
  return MakeGrid<double>({ n - 1, n - 1, n - 1 },
    [h](int i, int j, int k) { return MarschnerLobb(-1.0 + h * i, -1.0 + h * j, -1.0 + h * k); });
}

// The trilinear field at depth t, in long double. On (or within 1e-9 of) a
// face the point belongs to both neighbouring cells; a valid one is used if
// there is one, NaN is returned when every candidate cell has a non-finite
// vertex.
template <typename T>
long double RefAt(const Grid<T>& g, const IndexRay& r, long double t)
{
  long double p[3];
  int cand[3][2];
  int nc[3];
  for (int a = 0; a < 3; ++a)
  {
    p[a] = r.origin[a] + t * static_cast<long double>(r.direction[a]);
    nc[a] = 0;
    for (long double off : { -1e-9L, 1e-9L })
    {
      long double c = std::floor(p[a] + off);
      c = std::min(std::max(c, 0.0L), static_cast<long double>(g.Cells[a] - 1));
      const int ci = static_cast<int>(c);
      if (nc[a] == 0 || cand[a][0] != ci)
      {
        cand[a][nc[a]++] = ci;
      }
    }
  }
  for (int i0 = 0; i0 < nc[0]; ++i0)
  {
    for (int i1 = 0; i1 < nc[1]; ++i1)
    {
      for (int i2 = 0; i2 < nc[2]; ++i2)
      {
        const int c[3] = { cand[0][i0], cand[1][i1], cand[2][i2] };
        long double s[8];
        bool ok = true;
        for (int v = 0; v < 8; ++v)
        {
          s[v] = g.Value(c[0] + (v & 1), c[1] + ((v >> 1) & 1), c[2] + ((v >> 2) & 1));
          ok = ok && std::isfinite(s[v]);
        }
        if (!ok)
        {
          continue;
        }
        const long double x = p[0] - c[0], y = p[1] - c[1], z = p[2] - c[2];
        const long double X = 1 - x, Y = 1 - y, Z = 1 - z;
        return s[0] * X * Y * Z + s[1] * x * Y * Z + s[2] * X * y * Z + s[3] * x * y * Z +
          s[4] * X * Y * z + s[5] * x * Y * z + s[6] * X * y * z + s[7] * x * y * z;
      }
    }
  }
  return std::numeric_limits<long double>::quiet_NaN();
}

// Independent clipping (long double slabs). Returns false on a miss.
bool RefClip(const std::array<int, 3>& cells, const IndexRay& r, double tMin, double tMax,
  long double& t0, long double& t1)
{
  t0 = tMin;
  t1 = tMax;
  bool moving = false;
  for (int a = 0; a < 3; ++a)
  {
    const long double o = r.origin[a], d = r.direction[a];
    if (d == 0)
    {
      if (o < 0 || o > cells[a])
      {
        t0 = 1;
        t1 = -1; // a definite miss
        return false;
      }
      continue;
    }
    moving = true;
    long double ta = -o / d, tb = (cells[a] - o) / d;
    if (tb < ta)
    {
      std::swap(ta, tb);
    }
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return moving && t0 < t1;
}

long double Eps(long double t)
{
  return 1e-9L * (1.0L + std::fabs(t));
}

// Depths in (a, b), away from both ends, where the ray crosses an interior
// cell face; crossings closer than Eps are merged (a ray through an edge).
std::vector<long double> Crossings(
  const std::array<int, 3>& cells, const IndexRay& r, long double a, long double b)
{
  std::vector<long double> c;
  for (int ax = 0; ax < 3; ++ax)
  {
    const long double d = r.direction[ax];
    if (d == 0)
    {
      continue;
    }
    for (int k = 1; k < cells[ax]; ++k)
    {
      const long double t = (k - static_cast<long double>(r.origin[ax])) / d;
      if (t > a + Eps(a) && t < b - Eps(b))
      {
        c.push_back(t);
      }
    }
  }
  std::sort(c.begin(), c.end());
  std::vector<long double> m;
  for (long double t : c)
  {
    if (m.empty() || t - m.back() > Eps(t))
    {
      m.push_back(t);
    }
  }
  return m;
}

// Dense evaluation of the field on [a, b]: the ends, every crossing, and
// `per` points inside each piece between crossings.
template <typename T>
std::vector<long double> Dense(const Grid<T>& g, const IndexRay& r, long double a, long double b,
  const std::vector<long double>& cross, int per = 8)
{
  std::vector<long double> bounds{ a };
  bounds.insert(bounds.end(), cross.begin(), cross.end());
  bounds.push_back(b);
  std::vector<long double> v;
  for (std::size_t p = 0; p + 1 < bounds.size(); ++p)
  {
    for (int i = 0; i < per; ++i)
    {
      v.push_back(RefAt(g, r, bounds[p] + (bounds[p + 1] - bounds[p]) * i / per));
    }
  }
  v.push_back(RefAt(g, r, b));
  return v;
}

// The true field between depths a and b along r: the cell faces crossed,
// the dense values (Dense) and their range.
struct FieldBetween
{
  std::vector<long double> Crossed;
  std::vector<long double> Values;
  long double Lo;
  long double Hi;
};

template <typename T>
FieldBetween Between(const Grid<T>& g, const IndexRay& r, long double a, long double b)
{
  FieldBetween f;
  f.Crossed = Crossings(g.Cells, r, a, b);
  f.Values = Dense(g, r, a, b, f.Crossed);
  f.Lo = *std::min_element(f.Values.begin(), f.Values.end());
  f.Hi = *std::max_element(f.Values.begin(), f.Values.end());
  return f;
}

// Worst deviation of v from monotonicity (in the direction of v.back() -
// v.front(); both directions when they are equal).
long double MonotoneViolation(const std::vector<long double>& v)
{
  const long double d = v.back() - v.front();
  long double runMax = v.front(), runMin = v.front(), worst = 0;
  for (long double x : v)
  {
    if (d >= 0)
    {
      runMax = std::max(runMax, x);
      worst = std::max(worst, runMax - x);
    }
    if (d <= 0)
    {
      runMin = std::min(runMin, x);
      worst = std::max(worst, x - runMin);
    }
  }
  return worst;
}

// ---------------------------------------------------------------------------
// Rays

enum RayKind
{
  Generic,
  AxisAligned,
  Diagonal,
  ThroughVertex,
  AlongFace,
  AlongEdge,
  GrazingCorner,
  TinyComponent,
  StartsInside,
  NumRayKinds
};

struct RayCase
{
  IndexRay Ray;
  double TMin;
  double TMax;
  RayKind Kind;
};

struct RayMaker
{
  std::mt19937_64 Rng;
  std::uniform_real_distribution<double> U{ 0.0, 1.0 };
  std::array<int, 3> Cells;

  RayMaker(unsigned seed, std::array<int, 3> cells)
    : Rng(seed)
    , Cells(cells)
  {
  }

  double Unit() { return this->U(this->Rng); }
  int Int(int n) { return static_cast<int>(this->Rng() % static_cast<unsigned>(n)); }
  double Sign() { return (this->Rng() & 1) ? 1.0 : -1.0; }
  std::array<double, 3> Dir()
  {
    std::normal_distribution<double> n;
    std::array<double, 3> d{ n(this->Rng), n(this->Rng), n(this->Rng) };
    const double l = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    // World units differ from index units: scale the direction.
    const double s = std::pow(4.0, 2.0 * this->Unit() - 1.0) / l;
    for (double& c : d)
    {
      c *= s;
    }
    return d;
  }
  std::array<double, 3> InsidePoint()
  {
    return { this->Unit() * this->Cells[0], this->Unit() * this->Cells[1],
      this->Unit() * this->Cells[2] };
  }
  // A ray through `target` with direction d, origin some way back.
  IndexRay Through(const std::array<double, 3>& target, const std::array<double, 3>& d)
  {
    const double back = 5.0 + 20.0 * this->Unit();
    IndexRay r;
    r.direction = d;
    for (int a = 0; a < 3; ++a)
    {
      r.origin[a] = target[a] - back * d[a];
    }
    return r;
  }

  RayCase Next(int kind)
  {
    RayCase c{ {}, -kInf, kInf, static_cast<RayKind>(kind) };
    switch (kind)
    {
      case Generic:
        c.Ray = this->Through(this->InsidePoint(), this->Dir());
        break;
      case AxisAligned:
      {
        auto p = this->InsidePoint();
        std::array<double, 3> d{ 0, 0, 0 };
        const int a = this->Int(3);
        d[a] = this->Sign() * (0.5 + this->Unit());
        for (int b = 0; b < 3; ++b)
        {
          if (b != a && (this->Rng() & 1))
          {
            p[b] = this->Int(this->Cells[b] + 1); // on a face or an edge
          }
        }
        c.Ray = this->Through(p, d);
        break;
      }
      case Diagonal:
      {
        std::array<double, 3> p{ double(this->Int(this->Cells[0] + 1)),
          double(this->Int(this->Cells[1] + 1)), double(this->Int(this->Cells[2] + 1)) };
        const double s = 0.5 + this->Unit();
        c.Ray = this->Through(p, { this->Sign() * s, this->Sign() * s, this->Sign() * s });
        break;
      }
      case ThroughVertex:
      {
        std::array<double, 3> p{ double(this->Int(this->Cells[0] + 1)),
          double(this->Int(this->Cells[1] + 1)), double(this->Int(this->Cells[2] + 1)) };
        c.Ray = this->Through(p, this->Dir());
        break;
      }
      case AlongFace:
      {
        auto p = this->InsidePoint();
        auto d = this->Dir();
        const int a = this->Int(3);
        p[a] = this->Int(this->Cells[a] + 1); // includes the patch's own faces
        d[a] = 0.0;
        c.Ray = this->Through(p, d);
        break;
      }
      case AlongEdge:
      {
        auto p = this->InsidePoint();
        std::array<double, 3> d{ 0, 0, 0 };
        const int a = this->Int(3);
        for (int b = 0; b < 3; ++b)
        {
          if (b != a)
          {
            p[b] = this->Int(this->Cells[b] + 1);
          }
        }
        d[a] = this->Sign() * (0.5 + this->Unit());
        if (this->Rng() & 1)
        {
          // A face diagonal instead: along the face, through its vertices.
          const int b = (a + 1) % 3;
          p[a] = this->Int(this->Cells[a] + 1);
          d[b] = this->Sign() * std::fabs(d[a]);
        }
        c.Ray = this->Through(p, d);
        break;
      }
      case GrazingCorner:
      {
        // Through a point at 1e-15..1e-3 from a corner or an edge of the
        // box, inside or outside.
        std::array<double, 3> p;
        for (int a = 0; a < 3; ++a)
        {
          p[a] = (this->Rng() & 1) ? 0.0 : this->Cells[a];
        }
        if (this->Rng() & 1)
        {
          const int a = this->Int(3);
          p[a] = this->Unit() * this->Cells[a];
        }
        const double eps = std::pow(10.0, -15.0 + 12.0 * this->Unit());
        for (int a = 0; a < 3; ++a)
        {
          p[a] += this->Sign() * eps * this->Unit();
        }
        c.Ray = this->Through(p, this->Dir());
        break;
      }
      case TinyComponent:
      {
        auto d = this->Dir();
        const int a = this->Int(3);
        d[a] = this->Sign() * std::pow(10.0, -14.0 + 10.0 * this->Unit());
        c.Ray = this->Through(this->InsidePoint(), d);
        break;
      }
      default: // StartsInside: origin inside, tMin/tMax cut the ray
      {
        c.Ray.origin = this->InsidePoint();
        c.Ray.direction = this->Dir();
        c.TMin = (this->Rng() & 1) ? 0.0 : -3.0 * this->Unit();
        c.TMax = c.TMin + 6.0 * this->Unit();
        break;
      }
    }
    if (kind != StartsInside && this->Int(4) == 0)
    {
      // Sometimes clip by [tMin, tMax] too.
      c.TMin = 5.0 + 10.0 * this->Unit();
      c.TMax = c.TMin + 10.0 * this->Unit();
    }
    return c;
  }
};

// ---------------------------------------------------------------------------
// Checks

struct Expect
{
  bool Finite = true;      // data has no non-finite vertex
  bool Monotone = false;   // adaptive: monotone between consecutive samples
  double ValueTol = 1e-9;  // absolute tolerance of the sample values
  double RangeSlack = 0.0; // absolute slack of the monotonicity check
};

// Checks valid for every sampler output: clipping, strictly increasing
// finite depths, values equal to the trilinear field, and the non-finite
// structure (finite-finite segments see only valid cells, segments touching
// a NaN marker see only empty cells).
template <typename T>
void CheckCommon(const Grid<T>& g, const RayCase& rc, const SampleList& s, const Expect& e)
{
  long double t0 = 0, t1 = 0;
  if (!RefClip(g.Cells, rc.Ray, rc.TMin, rc.TMax, t0, t1) && t1 - t0 < -Eps(t0))
  {
    ASSERT_TRUE(s.empty()) << "samples on a ray that misses";
    return;
  }
  if (t1 - t0 < Eps(t0))
  {
    // Touching or clipping a corner: too short to tell, nothing or a proper
    // sampling are both right; a lone sample can only be a gap marker.
    if (s.empty())
    {
      return;
    }
    if (s.size() == 1)
    {
      ASSERT_TRUE(std::isnan(s[0].value)) << "a lone valid sample";
    }
  }
  else
  {
    ASSERT_FALSE(s.empty()) << "no sample on a ray that hits";
  }
  for (std::size_t i = 0; i < s.size(); ++i)
  {
    ASSERT_TRUE(std::isfinite(s[i].depth)) << i;
    if (i > 0)
    {
      ASSERT_GT(s[i].depth, s[i - 1].depth) << "depths not strictly increasing at " << i;
    }
    ASSERT_GE(s[i].depth, t0 - Eps(t0));
    ASSERT_LE(s[i].depth, t1 + Eps(t1));
  }
  if (e.Finite)
  {
    ASSERT_GE(s.size(), 2u);
    EXPECT_NEAR(s.front().depth, static_cast<double>(t0), static_cast<double>(Eps(t0)));
    EXPECT_NEAR(s.back().depth, static_cast<double>(t1), static_cast<double>(Eps(t1)));
  }
  for (std::size_t i = 0; i < s.size(); ++i)
  {
    if (e.Finite)
    {
      ASSERT_TRUE(std::isfinite(s[i].value)) << i;
    }
    if (std::isfinite(s[i].value))
    {
      const long double ref = RefAt(g, rc.Ray, s[i].depth);
      ASSERT_TRUE(std::isfinite(ref)) << "a finite sample in an empty cell, depth " << s[i].depth;
      ASSERT_NEAR(s[i].value, static_cast<double>(ref), e.ValueTol) << "sample " << i;
    }
    else if (i > 0)
    {
      ASSERT_TRUE(std::isfinite(s[i - 1].value)) << "two consecutive gap markers";
    }
  }
  if (!e.Finite)
  {
    // Segments, with the patch entry and exit as virtual boundaries.
    std::vector<Sample> b;
    b.push_back(Sample{ static_cast<double>(t0), 0.0 });
    b.insert(b.end(), s.begin(), s.end());
    b.push_back(Sample{ static_cast<double>(t1), 0.0 });
    for (std::size_t i = 0; i + 1 < b.size(); ++i)
    {
      const long double a = b[i].depth, c = b[i + 1].depth;
      if (c - a < 2 * Eps(c))
      {
        continue; // entry/exit coinciding with a sample
      }
      const bool edge = i == 0 || i + 2 == b.size();
      const bool gap = !std::isfinite(b[i].value) || !std::isfinite(b[i + 1].value);
      if (edge && !gap)
      {
        // Between the patch entry and a first finite sample (or a last one
        // and the exit) there is room only if that room is empty and
        // unmarked, which is wrong.
        FAIL() << "finite first/last sample away from the patch entry/exit";
      }
      std::vector<long double> bounds{ a };
      const auto cr = Crossings(g.Cells, rc.Ray, a, c);
      bounds.insert(bounds.end(), cr.begin(), cr.end());
      bounds.push_back(c);
      for (std::size_t p = 0; p + 1 < bounds.size(); ++p)
      {
        const long double m = 0.5L * (bounds[p] + bounds[p + 1]);
        const bool valid = std::isfinite(RefAt(g, rc.Ray, m));
        ASSERT_EQ(valid, !gap) << "segment [" << static_cast<double>(a) << ", "
                               << static_cast<double>(c) << "] " << (gap ? "marked empty" : "valid")
                               << " but crosses a " << (valid ? "valid" : "empty") << " cell";
      }
    }
  }
  if (e.Monotone)
  {
    for (std::size_t i = 0; i + 1 < s.size(); ++i)
    {
      if (!std::isfinite(s[i].value) || !std::isfinite(s[i + 1].value))
      {
        continue;
      }
      const FieldBetween f = Between(g, rc.Ray, s[i].depth, s[i + 1].depth);
      ASSERT_LE(static_cast<double>(MonotoneViolation(f.Values)), e.RangeSlack)
        << "not monotone between samples " << i << " and " << i + 1;
    }
  }
}

// The tolerances between consecutive adaptive samples: a segment made of
// more than one cell interval is at most tol.Depth long, merges at most
// tol.Number intervals, and its value range is at most tol.Range. (The number
// of intervals is counted from the cell crossings; extremal points are
// always samples, so none is inside a segment.)
template <typename T>
void CheckTolerances(const Grid<T>& g, const RayCase& rc, const SampleList& s,
  const AdaptiveTolerances& tol, double slack, long& multi)
{
  for (std::size_t i = 0; i + 1 < s.size(); ++i)
  {
    if (!std::isfinite(s[i].value) || !std::isfinite(s[i + 1].value))
    {
      continue;
    }
    const long double a = s[i].depth, b = s[i + 1].depth;
    const FieldBetween f = Between(g, rc.Ray, a, b);
    if (f.Crossed.empty())
    {
      continue; // a single cell interval: no tolerance applies
    }
    ++multi;
    ASSERT_LE(static_cast<double>(b - a), tol.Depth * (1 + 1e-12) + 1e-12) << "segment " << i;
    ASSERT_LE(static_cast<long>(f.Crossed.size()) + 1, static_cast<long>(tol.Number))
      << "segment " << i;
    ASSERT_LE(static_cast<double>(f.Hi - f.Lo), tol.Range + slack) << "segment " << i;
  }
}

template <typename T>
SampleList Adaptive(const Grid<T>& g, const RayCase& rc, const AdaptiveTolerances& tol)
{
  SampleList s;
  apv::SampleAdaptive(g.View(), rc.Ray, rc.TMin, rc.TMax, tol, s);
  return s;
}

template <typename T>
SampleList Uniform(const Grid<T>& g, const RayCase& rc, double step)
{
  SampleList s;
  apv::SampleUniform(g.View(), rc.Ray, rc.TMin, rc.TMax, step, s);
  return s;
}

Grid<double> RandomGrid(unsigned seed, std::array<int, 3> cells)
{
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  return MakeGrid<double>(cells, [&](int, int, int) { return U(rng); });
}

Grid<double> SmoothGrid(std::array<int, 3> cells)
{
  return MakeGrid<double>(cells,
    [](int i, int j, int k)
    { return std::sin(0.45 * i + 0.3) * std::cos(0.35 * j) + 0.25 * std::sin(0.6 * k + 1.0); });
}

// Runs the adaptive sampler on many rays of every kind through g and checks
// everything that applies.
void RunAdaptiveChecks(const Grid<double>& g, const AdaptiveTolerances& tol, unsigned seed,
  int rays, bool checkTolerances, const char* name)
{
  double lo, hi;
  ValueRange(g, lo, hi);
  const double slack = 1e-9 * (hi - lo);
  Expect e;
  e.Monotone = true;
  e.RangeSlack = slack;
  e.ValueTol = 1e-9 * std::max(std::fabs(lo), std::fabs(hi));
  RayMaker maker(seed, g.Cells);
  long samples = 0, multi = 0;
  for (int n = 0; n < rays; ++n)
  {
    const RayCase rc = maker.Next(n % NumRayKinds);
    const SampleList s = Adaptive(g, rc, tol);
    samples += static_cast<long>(s.size());
    CheckCommon(g, rc, s, e);
    if (checkTolerances)
    {
      CheckTolerances(g, rc, s, tol, slack, multi);
    }
    if (testing::Test::HasFatalFailure())
    {
      FAIL() << name << ": ray " << n << " kind " << rc.Kind << " origin (" << rc.Ray.origin[0]
             << ", " << rc.Ray.origin[1] << ", " << rc.Ray.origin[2] << ") direction ("
             << rc.Ray.direction[0] << ", " << rc.Ray.direction[1] << ", " << rc.Ray.direction[2]
             << ") t [" << rc.TMin << ", " << rc.TMax << "]";
    }
  }
  std::cout << name << ": " << rays << " rays, " << samples << " samples, " << multi
            << " merged segments checked\n";
}

// ---------------------------------------------------------------------------
// Tests

TEST(PatchSampler, DepthsStrictlyIncreasingOnRandomRays)
{
  const Grid<double> g = RandomGrid(1, { 7, 5, 9 });
  // Tolerances that merge a lot, and none at all.
  RunAdaptiveChecks(g, AdaptiveTolerances{ 3.0, 6, 0.5 }, 11, 20000, false, "random/merging");
  RunAdaptiveChecks(g, AdaptiveTolerances{ 0.0, 1, 0.0 }, 12, 5000, false, "random/no merging");
  // The uniform sampler on the same kinds of rays.
  RayMaker maker(13, g.Cells);
  Expect e;
  for (int n = 0; n < 10000; ++n)
  {
    const RayCase rc = maker.Next(n % NumRayKinds);
    CheckCommon(g, rc, Uniform(g, rc, 0.37), e);
    if (HasFatalFailure())
    {
      FAIL() << "uniform ray " << n << " kind " << rc.Kind;
    }
  }
}

TEST(PatchSampler, DepthToleranceAlone)
{
  const AdaptiveTolerances tol{ 1.7, INT_MAX, kInf };
  RunAdaptiveChecks(RandomGrid(2, { 9, 8, 7 }), tol, 21, 4000, true, "depth/random");
  RunAdaptiveChecks(SmoothGrid({ 12, 10, 9 }), tol, 22, 4000, true, "depth/smooth");
}

TEST(PatchSampler, NumToleranceAlone)
{
  const AdaptiveTolerances tol{ kInf, 3, kInf };
  RunAdaptiveChecks(RandomGrid(3, { 9, 8, 7 }), tol, 31, 4000, true, "num/random");
  RunAdaptiveChecks(SmoothGrid({ 12, 10, 9 }), tol, 32, 4000, true, "num/smooth");
}

TEST(PatchSampler, RangeToleranceAlone)
{
  const AdaptiveTolerances tol{ kInf, INT_MAX, 0.05 };
  RunAdaptiveChecks(RandomGrid(4, { 9, 8, 7 }), tol, 41, 4000, true, "range/random");
  RunAdaptiveChecks(SmoothGrid({ 12, 10, 9 }), tol, 42, 4000, true, "range/smooth");
}

TEST(PatchSampler, AllTolerancesTogether)
{
  const AdaptiveTolerances tol{ 2.5, 4, 0.1 };
  RunAdaptiveChecks(RandomGrid(5, { 9, 8, 7 }), tol, 51, 4000, true, "all/random");
  RunAdaptiveChecks(SmoothGrid({ 12, 10, 9 }), tol, 52, 4000, true, "all/smooth");
  const Grid<double> ml = MarschnerLobbGrid(21);
  RunAdaptiveChecks(ml, AdaptiveTolerances{ 4.0, 8, 1.0 / 64 }, 53, 4000, true, "all/ML");
}

// On a linear ramp nothing but the tolerances can keep a sample, so each
// tolerance alone must merge maximally: the cell interval following each
// interior sample would break it.
// Steep cells are cut by value (AdaptiveBuilder::Subdivide), so the value
// range between any two consecutive samples, inside one cell interval too,
// stays within tol.Range: here every cell piece needs at most 50 cuts
// (values in [0, 1], tol.Range 0.02), below the limit of 64.
TEST(PatchSampler, SteepCellsAreCutWithinTheRangeTolerance)
{
  const Grid<double> g = RandomGrid(8, { 6, 7, 5 });
  const AdaptiveTolerances tol{ kInf, INT_MAX, 0.02 };
  const double slack = 1e-9;
  Expect e;
  e.Monotone = true;
  e.RangeSlack = slack;
  RayMaker maker(23, g.Cells);
  long segments = 0;
  double widest = 0.0;
  for (int n = 0; n < 4000; ++n)
  {
    const RayCase rc = maker.Next(n % NumRayKinds);
    const SampleList s = Adaptive(g, rc, tol);
    CheckCommon(g, rc, s, e);
    for (std::size_t i = 0; i + 1 < s.size(); ++i)
    {
      const FieldBetween f = Between(g, rc.Ray, s[i].depth, s[i + 1].depth);
      const double range = static_cast<double>(f.Hi - f.Lo);
      widest = std::max(widest, range);
      ++segments;
      ASSERT_LE(range, tol.Range + slack) << "segment " << i << " of ray " << n;
    }
    if (HasFatalFailure())
    {
      FAIL() << "ray " << n << " kind " << rc.Kind;
    }
  }
  std::cout << "subdivision: " << segments << " segments, widest value range " << widest
            << " (tol.Range " << tol.Range << ")\n";
}

// Merging through transparent ranges (AdaptiveTolerances::transparency).
// A transfer function over [0, 1] with opacity 0 on [0, 0.45] and on
// [0.7, 0.8]; the random field's values are in [0, 1].
apv::TransferFunctionTable PartlyTransparentTF()
{
  const int n = 41;
  std::vector<std::array<double, 3>> colors(n, { 0.8, 0.6, 0.4 });
  std::vector<double> opacities(n);
  for (int k = 0; k < n; ++k)
  {
    const double x = k / (n - 1.0);
    opacities[k] = (x <= 0.45 || (x >= 0.7 && x <= 0.8)) ? 0.0 : 0.5;
  }
  return apv::TransferFunctionTable(colors, opacities, 0.0, 1.0);
}

// Every segment that breaks tol.Number, tol.Range or monotonicity lies where
// the transfer function is transparent throughout (so it composites to
// nothing, like the samples it replaces); tol.Depth and everything else
// CheckCommon verifies hold for all; and fewer samples are needed.
TEST(PatchSampler, TransparentRangesAreMergedWhateverTheOtherTolerances)
{
  const Grid<double> g = RandomGrid(5, { 7, 5, 9 });
  const apv::TransferFunctionTable tf = PartlyTransparentTF();
  const AdaptiveTolerances plain{ 3.0, 4, 0.05 };
  AdaptiveTolerances aware = plain;
  aware.TransferFunction = &tf;
  const double slack = 1e-9;
  Expect e;
  e.ValueTol = 1e-9;
  RayMaker maker(21, g.Cells);
  long plainSamples = 0, awareSamples = 0, transparentSegments = 0;
  for (int n = 0; n < 5000; ++n)
  {
    const RayCase rc = maker.Next(n % NumRayKinds);
    const SampleList s = Adaptive(g, rc, aware);
    CheckCommon(g, rc, s, e);
    for (std::size_t i = 0; i + 1 < s.size(); ++i)
    {
      const long double a = s[i].depth, b = s[i + 1].depth;
      const FieldBetween f = Between(g, rc.Ray, a, b);
      const auto& cr = f.Crossed;
      const auto& v = f.Values;
      const long double lo = f.Lo;
      const long double hi = f.Hi;
      if (!cr.empty())
      {
        ASSERT_LE(static_cast<double>(b - a), plain.Depth * (1 + 1e-12) + 1e-12) << "segment " << i;
      }
      const bool withinTolerances = MonotoneViolation(v) <= slack &&
        (cr.empty() ||
          (static_cast<long>(cr.size()) + 1 <= plain.Number &&
            static_cast<double>(hi - lo) <= plain.Range + slack));
      if (!withinTolerances)
      {
        ++transparentSegments;
        ASSERT_FALSE(
          tf.RangeHasOpacity(static_cast<double>(lo) + slack, static_cast<double>(hi) - slack))
          << "segment " << i << " of ray " << n << " values [" << static_cast<double>(lo) << ", "
          << static_cast<double>(hi) << "]";
      }
    }
    if (HasFatalFailure())
    {
      FAIL() << "ray " << n << " kind " << rc.Kind;
    }
    awareSamples += static_cast<long>(s.size());
    plainSamples += static_cast<long>(Adaptive(g, rc, plain).size());
  }
  std::cout << "transparent merging: " << awareSamples << " samples instead of " << plainSamples
            << ", " << transparentSegments << " segments merged past the tolerances\n";
  EXPECT_GT(transparentSegments, 0);
  EXPECT_LT(awareSamples, plainSamples);
}

// With nothing transparent the samples are the paper's, to the bit; with
// everything transparent (and no depth limit) a patch is its entry and exit.
TEST(PatchSampler, TransparentMergingChangesNothingElse)
{
  const Grid<double> g = RandomGrid(6, { 6, 8, 5 });
  const std::vector<std::array<double, 3>> colors(16, { 1.0, 1.0, 1.0 });
  const apv::TransferFunctionTable opaque(colors, std::vector<double>(16, 0.3), 0.0, 1.0);
  const apv::TransferFunctionTable clear(colors, std::vector<double>(16, 0.0), 0.0, 1.0);
  const AdaptiveTolerances plain{ 2.0, 5, 0.05 };
  AdaptiveTolerances withOpaque = plain;
  withOpaque.TransferFunction = &opaque;
  AdaptiveTolerances withClear{ kInf, 5, 0.05 };
  withClear.TransferFunction = &clear;
  RayMaker maker(22, g.Cells);
  for (int n = 0; n < 3000; ++n)
  {
    const RayCase rc = maker.Next(n % NumRayKinds);
    const SampleList a = Adaptive(g, rc, plain);
    const SampleList b = Adaptive(g, rc, withOpaque);
    ASSERT_EQ(a.size(), b.size()) << "ray " << n;
    for (std::size_t i = 0; i < a.size(); ++i)
    {
      ASSERT_EQ(a[i].depth, b[i].depth) << "ray " << n << " sample " << i;
      ASSERT_EQ(a[i].value, b[i].value) << "ray " << n << " sample " << i;
    }
    const SampleList c = Adaptive(g, rc, withClear);
    ASSERT_TRUE(c.empty() || c.size() == 2) << "ray " << n << ": " << c.size() << " samples";
  }
}

TEST(PatchSampler, EachToleranceIsTightOnARamp)
{
  const Grid<double> g = MakeGrid<double>(
    { 12, 9, 10 }, [](int i, int j, int k) { return 0.1 * i + 0.2 * j + 0.3 * k; });
  const AdaptiveTolerances tols[3] = { { 2.3, INT_MAX, kInf }, { kInf, 3, kInf },
    { kInf, INT_MAX, 0.35 } };
  for (int which = 0; which < 3; ++which)
  {
    const AdaptiveTolerances& tol = tols[which];
    RayMaker maker(60u + static_cast<unsigned>(which), g.Cells);
    long checked = 0;
    for (int n = 0; n < 3000; ++n)
    {
      const RayCase rc = maker.Next(Generic);
      const SampleList s = Adaptive(g, rc, tol);
      Expect e;
      e.Monotone = true;
      e.RangeSlack = 1e-12;
      CheckCommon(g, rc, s, e);
      long multi = 0;
      CheckTolerances(g, rc, s, tol, 1e-12, multi);
      ASSERT_FALSE(HasFatalFailure()) << "ray " << n;
      for (std::size_t i = 1; i + 1 < s.size(); ++i)
      {
        const long double a = s[i - 1].depth, b = s[i].depth;
        // The end of the first cell interval after b.
        const auto after = Crossings(g.Cells, rc.Ray, b, s.back().depth);
        const long double e1 = after.empty() ? s.back().depth : after.front();
        switch (which)
        {
          case 0:
            ASSERT_GT(static_cast<double>(e1 - a), tol.Depth - 1e-9) << "ray " << n << " i " << i;
            break;
          case 1:
            ASSERT_EQ(static_cast<long>(Crossings(g.Cells, rc.Ray, a, b).size()) + 1, tol.Number)
              << "ray " << n << " i " << i;
            break;
          default:
            ASSERT_GT(static_cast<double>(std::fabs(RefAt(g, rc.Ray, e1) - RefAt(g, rc.Ray, a))),
              tol.Range - 1e-9)
              << "ray " << n << " i " << i;
            break;
        }
        ++checked;
      }
    }
    std::cout << "tolerance " << which << ": " << checked << " kept samples shown necessary\n";
    EXPECT_GT(checked, 1000);
  }
}

TEST(PatchSampler, MonotoneFieldGivesOneIntervalPerPatch)
{
  // A ramp over 16 x 12 x 10 cells, cut into patches of 4 x 6 x 5 cells
  // (views into the same array): every ray through a patch gives its entry
  // and exit only, including rays perpendicular to the gradient (where the
  // field is constant up to rounding) and rays on faces and edges.
  const Grid<double> big = MakeGrid<double>(
    { 16, 12, 10 }, [](int i, int j, int k) { return 1.0 * i - 2.0 * j + 3.0 * k; });
  const AdaptiveTolerances loose{ 1e30, INT_MAX, 1e30 };
  RayMaker maker(7, big.Cells);
  long rays = 0;
  for (int n = 0; n < 3000; ++n)
  {
    RayCase rc = maker.Next(n % NumRayKinds);
    if (n % 5 == 0)
    {
      // Perpendicular to the gradient (1, -2, 3).
      rc.Ray.direction = { 2.0, 1.0, 0.0 };
    }
    for (int pi = 0; pi < 4; ++pi)
    {
      for (int pj = 0; pj < 2; ++pj)
      {
        for (int pk = 0; pk < 2; ++pk)
        {
          const std::array<int, 3> cells{ 4, 6, 5 };
          const int oi = 4 * pi, oj = 6 * pj, ok = 5 * pk;
          PatchView<double> view{ big.Data.data() + big.Index(oi, oj, ok), big.Strides, cells };
          RayCase local = rc;
          local.Ray.origin = { rc.Ray.origin[0] - oi, rc.Ray.origin[1] - oj,
            rc.Ray.origin[2] - ok };
          SampleList s;
          apv::SampleAdaptive(view, local.Ray, local.TMin, local.TMax, loose, s);
          long double t0, t1;
          if (RefClip(cells, local.Ray, local.TMin, local.TMax, t0, t1) && t1 - t0 > Eps(t0))
          {
            ASSERT_EQ(s.size(), 2u)
              << "ray " << n << " kind " << rc.Kind << " patch " << pi << pj << pk;
            ++rays;
          }
          else
          {
            ASSERT_LE(s.size(), 2u);
          }
        }
      }
    }
  }
  std::cout << rays << " ray/patch pairs, all with exactly 2 samples\n";
}

TEST(PatchSampler, SampleValuesAreTrilinear)
{
  // Float data, values far from zero (an offset), and z-fastest memory.
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const Grid<float> g = MakeGrid<float>(
    { 6, 7, 8 }, [&](int, int, int) { return 1000.0 + U(rng); }, true);
  const Grid<double> gd = AsDouble(g);
  RayMaker maker(9, g.Cells);
  Expect e;
  e.Monotone = true;
  e.RangeSlack = 1e-9;
  e.ValueTol = 1e-10;
  for (int n = 0; n < 5000; ++n)
  {
    const RayCase rc = maker.Next(n % NumRayKinds);
    SampleList s;
    apv::SampleAdaptive(g.View(), rc.Ray, rc.TMin, rc.TMax, AdaptiveTolerances{ 2.0, 4, 0.2 }, s);
    CheckCommon(gd, rc, s, e);
    SampleList u;
    apv::SampleUniform(g.View(), rc.Ray, rc.TMin, rc.TMax, 0.3, u);
    Expect eu = e;
    eu.Monotone = false;
    CheckCommon(gd, rc, u, eu);
    ASSERT_FALSE(HasFatalFailure()) << "ray " << n << " kind " << rc.Kind;
  }
}

TEST(PatchSampler, UniformSamplesAtGlobalMultiplesOfStep)
{
  const Grid<double> g = SmoothGrid({ 8, 6, 7 });
  RayMaker maker(10, g.Cells);
  for (int n = 0; n < 5000; ++n)
  {
    const RayCase rc = maker.Next(n % NumRayKinds);
    const double step = (n % 3 == 0) ? 0.5 : 0.1 + 0.9 * maker.Unit();
    const SampleList s = Uniform(g, rc, step);
    CheckCommon(g, rc, s, Expect{});
    ASSERT_FALSE(HasFatalFailure()) << "ray " << n;
    if (s.size() < 2)
    {
      continue;
    }
    // Interior samples: exactly double(k) * step for consecutive k, and
    // every such depth strictly inside is present.
    const double tE = s.front().depth, tX = s.back().depth;
    double k = std::floor(tE / step) - 2;
    while (k * step <= tE)
    {
      k += 1;
    }
    for (std::size_t i = 1; i + 1 < s.size(); ++i, k += 1)
    {
      ASSERT_EQ(s[i].depth, k * step) << "ray " << n << " sample " << i;
    }
    ASSERT_FALSE(k * step < tX) << "ray " << n << ": a multiple of step is missing before the exit";
  }
}

TEST(PatchSampler, UniformAdjacentPatchesAgree)
{
  // Two patches side by side along x (cells [0, 5] and [5, 11]) of one
  // array: the union of their samples is the samples of the whole.
  const Grid<double> whole = SmoothGrid({ 11, 6, 7 });
  RayMaker maker(11, whole.Cells);
  for (int n = 0; n < 3000; ++n)
  {
    RayCase rc = maker.Next(Generic);
    const double step = 0.25 + 0.5 * maker.Unit();
    const PatchView<double> a{ whole.Data.data(), whole.Strides, { 5, 6, 7 } };
    const PatchView<double> b{ whole.Data.data() + whole.Index(5, 0, 0), whole.Strides,
      { 6, 6, 7 } };
    IndexRay rb = rc.Ray;
    rb.origin[0] -= 5.0;
    SampleList sa, sb, sw;
    apv::SampleUniform(a, rc.Ray, rc.TMin, rc.TMax, step, sa);
    apv::SampleUniform(b, rb, rc.TMin, rc.TMax, step, sb);
    apv::SampleUniform(whole.View(), rc.Ray, rc.TMin, rc.TMax, step, sw);
    // Interior samples of the whole = interior samples of both parts, plus
    // the patch boundary when both parts are hit.
    std::vector<double> parts;
    for (const SampleList* p : { &sa, &sb })
    {
      for (std::size_t i = 1; i + 1 < p->size(); ++i)
      {
        parts.push_back((*p)[i].depth);
      }
    }
    std::vector<double> inner;
    for (std::size_t i = 1; i + 1 < sw.size(); ++i)
    {
      inner.push_back(sw[i].depth);
    }
    std::sort(parts.begin(), parts.end());
    std::vector<double> missing;
    std::set_difference(
      inner.begin(), inner.end(), parts.begin(), parts.end(), std::back_inserter(missing));
    ASSERT_LE(missing.size(), 1u) << "ray " << n;
    if (missing.size() == 1)
    {
      // Only a multiple of step on the shared face may be the parts' exit
      // and entry instead.
      ASSERT_FALSE(sa.empty() || sb.empty());
      EXPECT_NEAR(missing[0], sa.back().depth, 1e-9);
      EXPECT_NEAR(missing[0], sb.front().depth, 1e-9);
    }
    std::vector<double> extra;
    std::set_difference(
      parts.begin(), parts.end(), inner.begin(), inner.end(), std::back_inserter(extra));
    ASSERT_TRUE(extra.empty()) << "ray " << n;
  }
}

// A row of 10 cells along x, values equal to i, and rays along the row at
// (y, z) = (1.5, 1.5); t = x + 2.
Grid<double> Row(double bad, std::initializer_list<int> badColumns)
{
  Grid<double> g = MakeGrid<double>({ 10, 3, 3 }, [](int i, int, int) { return double(i); });
  for (int i : badColumns)
  {
    g.At(i, 1, 1) = bad; // in every cell (i-1, 1, 1) and (i, 1, 1)
  }
  return g;
}

void ExpectSamples(const SampleList& s, const std::vector<Sample>& want, const char* what)
{
  ASSERT_EQ(s.size(), want.size()) << what;
  for (std::size_t i = 0; i < s.size(); ++i)
  {
    EXPECT_NEAR(s[i].depth, want[i].depth, 1e-12) << what << " sample " << i;
    if (std::isnan(want[i].value))
    {
      EXPECT_TRUE(std::isnan(s[i].value)) << what << " sample " << i;
    }
    else
    {
      EXPECT_NEAR(s[i].value, want[i].value, 1e-12) << what << " sample " << i;
    }
  }
}

TEST(PatchSampler, NonFiniteCellsAreEmpty)
{
  const IndexRay fwd{ { -2.0, 1.5, 1.5 }, { 1.0, 0.0, 0.0 } };
  const IndexRay bwd{ { 12.0, 1.5, 1.5 }, { -1.0, 0.0, 0.0 } };
  const AdaptiveTolerances loose{ 1e30, INT_MAX, 1e30 };
  for (double bad : { kNaN, kInf, -kInf })
  {
    SampleList s;
    // A run inside: cells 3 and 4 (x in [3, 5], t in [5, 7]).
    const Grid<double> mid = Row(bad, { 4 });
    apv::SampleAdaptive(mid.View(), fwd, -kInf, kInf, loose, s);
    ExpectSamples(s, { { 2, 0 }, { 5, 3 }, { 6, kNaN }, { 7, 5 }, { 12, 10 } }, "inside");
    s.clear();
    apv::SampleAdaptive(mid.View(), bwd, -kInf, kInf, loose, s);
    ExpectSamples(s, { { 2, 10 }, { 7, 5 }, { 8, kNaN }, { 9, 3 }, { 12, 0 } }, "backwards");
    s.clear();
    apv::SampleUniform(mid.View(), fwd, -kInf, kInf, 1.0, s);
    ExpectSamples(s,
      { { 2, 0 }, { 3, 1 }, { 4, 2 }, { 5, 3 }, { 6, kNaN }, { 7, 5 }, { 8, 6 }, { 9, 7 },
        { 10, 8 }, { 11, 9 }, { 12, 10 } },
      "uniform inside");

    // A run at the entry (cell 0) and one at the exit (cell 9).
    const Grid<double> ends = Row(bad, { 0, 10 });
    s.clear();
    apv::SampleAdaptive(ends.View(), fwd, -kInf, kInf, loose, s);
    ExpectSamples(s, { { 2.5, kNaN }, { 3, 1 }, { 11, 9 }, { 11.5, kNaN } }, "entry and exit");
    s.clear();
    apv::SampleUniform(ends.View(), fwd, -kInf, kInf, 2.0, s);
    ExpectSamples(s,
      { { 2.5, kNaN }, { 3, 1 }, { 4, 2 }, { 6, 4 }, { 8, 6 }, { 10, 8 }, { 11, 9 },
        { 11.5, kNaN } },
      "uniform entry and exit");

    // Two runs, and a ray only through empty cells.
    const Grid<double> two = Row(bad, { 2, 7 });
    s.clear();
    apv::SampleAdaptive(two.View(), fwd, -kInf, kInf, loose, s);
    ExpectSamples(s,
      { { 2, 0 }, { 3, 1 }, { 4, kNaN }, { 5, 3 }, { 8, 6 }, { 9, kNaN }, { 10, 8 }, { 12, 10 } },
      "two runs");
    Grid<double> all = Row(bad, {});
    std::fill(all.Data.begin(), all.Data.end(), bad);
    s.clear();
    apv::SampleAdaptive(all.View(), fwd, -kInf, kInf, loose, s);
    ExpectSamples(s, { { 7, kNaN } }, "all empty");
    s.clear();
    apv::SampleUniform(all.View(), fwd, -kInf, kInf, 0.5, s);
    ExpectSamples(s, { { 7, kNaN } }, "uniform all empty");
    // Clipped by tMax inside the run: the marker is in the middle of the
    // clipped run.
    s.clear();
    apv::SampleAdaptive(mid.View(), fwd, 0.0, 6.0, loose, s);
    ExpectSamples(s, { { 2, 0 }, { 5, 3 }, { 5.5, kNaN } }, "clipped in the run");
  }
}

TEST(PatchSampler, RandomNonFiniteCells)
{
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const Grid<float> g = MakeGrid<float>({ 9, 8, 7 },
    [&](int, int, int)
    {
      const double r = U(rng);
      return r < 0.03 ? kNaN : r < 0.05 ? (r < 0.04 ? kInf : -kInf) : U(rng);
    });
  const Grid<double> gd = AsDouble(g);
  RayMaker maker(13, g.Cells);
  Expect e;
  e.Finite = false;
  e.Monotone = true;
  e.RangeSlack = 1e-9;
  long markers = 0;
  for (int n = 0; n < 6000; ++n)
  {
    // Rays off faces and edges only: on a face the two neighbouring cells
    // may be one valid and one empty, and either choice is right.
    const RayCase rc = maker.Next(n % 3 == 0 ? StartsInside : n % 3 == 1 ? TinyComponent : Generic);
    SampleList s;
    apv::SampleAdaptive(g.View(), rc.Ray, rc.TMin, rc.TMax, AdaptiveTolerances{ 3.0, 5, 0.3 }, s);
    CheckCommon(gd, rc, s, e);
    for (const Sample& x : s)
    {
      markers += std::isnan(x.value) ? 1 : 0;
    }
    SampleList u;
    apv::SampleUniform(g.View(), rc.Ray, rc.TMin, rc.TMax, 0.4, u);
    Expect eu = e;
    eu.Monotone = false;
    CheckCommon(gd, rc, u, eu);
    ASSERT_FALSE(HasFatalFailure()) << "ray " << n << " kind " << rc.Kind;
  }
  std::cout << markers << " gap markers checked\n";
  EXPECT_GT(markers, 1000);
}

TEST(PatchSampler, RaysThatMissAppendNothing)
{
  const Grid<double> g = SmoothGrid({ 4, 4, 4 });
  const AdaptiveTolerances tol{ 4.0, 8, 0.1 };
  auto none = [&](const IndexRay& r, double tMin, double tMax, const PatchView<double>& v)
  {
    SampleList s{ { -1.0, 42.0 } };
    apv::SampleAdaptive(v, r, tMin, tMax, tol, s);
    apv::SampleUniform(v, r, tMin, tMax, 0.5, s);
    return s.size() == 1 && s[0].depth == -1.0 && s[0].value == 42.0;
  };
  const PatchView<double> v = g.View();
  EXPECT_TRUE(none({ { -1, 5, 2 }, { 1, 0, 0 } }, -kInf, kInf, v));    // passes beside
  EXPECT_TRUE(none({ { -1, -1, -1 }, { 1, 1, 1 } }, -kInf, 0.5, v));   // stops before
  EXPECT_TRUE(none({ { -1, -1, -1 }, { 1, 1, 1 } }, 5.5, kInf, v));    // starts after
  EXPECT_TRUE(none({ { -1, -1, -1 }, { 1, 1, 1 } }, 3.0, 2.0, v));     // tMin > tMax
  EXPECT_TRUE(none({ { -1, -1, -1 }, { 1, 1, 1 } }, 2.0, 2.0, v));     // empty range
  EXPECT_TRUE(none({ { 2, 2, 2 }, { 0, 0, 0 } }, -kInf, kInf, v));     // no direction
  EXPECT_TRUE(none({ { 3, 5, 2 }, { 1, -1, 0 } }, -kInf, kInf, v));    // touches an edge
  EXPECT_TRUE(none({ { -1, 1, 1 }, { 1, -1, -1 } }, -kInf, kInf, v));  // touches a corner
  EXPECT_TRUE(none({ { kNaN, 1, 1 }, { 1, 0, 0 } }, -kInf, kInf, v));  // NaN origin
  EXPECT_TRUE(none({ { -1, 1, 1 }, { kNaN, 0, 0 } }, -kInf, kInf, v)); // NaN direction
  EXPECT_TRUE(none({ { -1, 1, 1 }, { 1, 0, 0 } }, kNaN, kInf, v));     // NaN tMin
  EXPECT_TRUE(none({ { -1, 1, 1 }, { 1, 0, 0 } }, -kInf, kNaN, v));    // NaN tMax
  EXPECT_TRUE(none({ { -1, 1, 1 }, { 1, 0, 0 } }, -kInf, kInf,
    PatchView<double>{ g.Data.data(), g.Strides, { 0, 4, 4 } })); // no cells
  // An edge and a corner clipped by about 1e-15: finite values, strictly
  // increasing depths.
  for (const IndexRay& r : { IndexRay{ { 3, 5 - 1e-15, 2 }, { 1, -1, 0 } },
         IndexRay{ { -1, 1 - 1e-15, 1 - 1e-15 }, { 1, -1, -1 } },
         IndexRay{ { 5, 5 - 4e-16, 5 - 4e-16 }, { -1, -1, -1 } } })
  {
    SampleList a, u;
    apv::SampleAdaptive(v, r, -kInf, kInf, tol, a);
    apv::SampleUniform(v, r, -kInf, kInf, 0.5, u);
    for (const SampleList* s : { &a, &u })
    {
      EXPECT_NE(s->size(), 1u);
      for (std::size_t i = 0; i < s->size(); ++i)
      {
        EXPECT_TRUE(std::isfinite((*s)[i].depth) && std::isfinite((*s)[i].value));
        if (i > 0)
        {
          EXPECT_GT((*s)[i].depth, (*s)[i - 1].depth);
        }
      }
    }
  }
}

TEST(PatchSampler, AppendsToTheCallersVector)
{
  const Grid<double> g = SmoothGrid({ 5, 5, 5 });
  const IndexRay r{ { -1.0, 0.3, 0.7 }, { 1.0, 0.6, 0.55 } };
  SampleList ref;
  apv::SampleAdaptive(g.View(), r, -kInf, kInf, AdaptiveTolerances{ 2, 4, 0.1 }, ref);
  ASSERT_GE(ref.size(), 2u);
  // Earlier content (even with larger depths) is kept and not compared with.
  SampleList s{ { 100.0, 1.0 }, { 200.0, 2.0 } };
  apv::SampleAdaptive(g.View(), r, -kInf, kInf, AdaptiveTolerances{ 2, 4, 0.1 }, s);
  ASSERT_EQ(s.size(), ref.size() + 2);
  EXPECT_EQ(s[0].depth, 100.0);
  EXPECT_EQ(s[1].depth, 200.0);
  for (std::size_t i = 0; i < ref.size(); ++i)
  {
    EXPECT_EQ(s[i + 2].depth, ref[i].depth);
    EXPECT_EQ(s[i + 2].value, ref[i].value);
  }
}

// The same integer-valued field in every scalar type gives bit-identical
// samples (the samplers compute in double), in x- and z-fastest layouts.
template <typename T>
class PatchSamplerTyped : public testing::Test
{
};
using ScalarTypes = testing::Types<char, signed char, unsigned char, short, unsigned short, int,
  unsigned int, long, unsigned long, long long, unsigned long long, float, double>;
TYPED_TEST_SUITE(PatchSamplerTyped, ScalarTypes);

TYPED_TEST(PatchSamplerTyped, SameSamplesAsDouble)
{
  auto f = [](int i, int j, int k) { return (i * 37 + j * 11 + k * 23 + i * j * k) % 100; };
  const Grid<double> gd = MakeGrid<double>({ 6, 5, 7 }, f);
  for (bool zFastest : { false, true })
  {
    const Grid<TypeParam> g = MakeGrid<TypeParam>({ 6, 5, 7 }, f, zFastest);
    RayMaker maker(14, g.Cells);
    for (int n = 0; n < 500; ++n)
    {
      const RayCase rc = maker.Next(n % NumRayKinds);
      const AdaptiveTolerances tol{ 2.0, 4, 20.0 };
      SampleList a, b, c, d;
      apv::SampleAdaptive(g.View(), rc.Ray, rc.TMin, rc.TMax, tol, a);
      apv::SampleAdaptive(gd.View(), rc.Ray, rc.TMin, rc.TMax, tol, b);
      apv::SampleUniform(g.View(), rc.Ray, rc.TMin, rc.TMax, 0.5, c);
      apv::SampleUniform(gd.View(), rc.Ray, rc.TMin, rc.TMax, 0.5, d);
      ASSERT_EQ(a.size(), b.size()) << n;
      ASSERT_EQ(c.size(), d.size()) << n;
      for (std::size_t i = 0; i < a.size(); ++i)
      {
        ASSERT_EQ(a[i].depth, b[i].depth);
        ASSERT_EQ(a[i].value, b[i].value);
      }
      for (std::size_t i = 0; i < c.size(); ++i)
      {
        ASSERT_EQ(c[i].depth, d[i].depth);
        ASSERT_EQ(c[i].value, d[i].value);
      }
    }
  }
}

// Parallel rays (an orthographic view) covering the bounding sphere of a
// box of n cells per axis, in index units (world unit = one voxel).
std::vector<IndexRay> RayBundle(int n, int pixels)
{
  const double d0[3] = { 0.6, 0.45, 0.66 };
  const double l = std::sqrt(d0[0] * d0[0] + d0[1] * d0[1] + d0[2] * d0[2]);
  const std::array<double, 3> d{ d0[0] / l, d0[1] / l, d0[2] / l };
  // An orthonormal basis (e1, e2) of the image plane.
  std::array<double, 3> e1{ d[1], -d[0], 0.0 };
  const double l1 = std::sqrt(e1[0] * e1[0] + e1[1] * e1[1]);
  for (double& c : e1)
  {
    c /= l1;
  }
  const std::array<double, 3> e2{ d[1] * e1[2] - d[2] * e1[1], d[2] * e1[0] - d[0] * e1[2],
    d[0] * e1[1] - d[1] * e1[0] };
  const double c = 0.5 * n, radius = 0.5 * std::sqrt(3.0) * n;
  std::vector<IndexRay> rays;
  for (int py = 0; py < pixels; ++py)
  {
    for (int px = 0; px < pixels; ++px)
    {
      const double a = radius * (2.0 * (px + 0.5) / pixels - 1.0);
      const double b = radius * (2.0 * (py + 0.5) / pixels - 1.0);
      IndexRay r;
      for (int k = 0; k < 3; ++k)
      {
        r.origin[k] = c + a * e1[k] + b * e2[k] - 2.0 * radius * d[k];
      }
      r.direction = d;
      rays.push_back(r);
    }
  }
  return rays;
}

TEST(PatchSampler, MarschnerLobbSamplesKeepThePaperTolerances)
{
  // fM = 6, alpha = 0.25 on [-1,1]^3 sampled at 41^3 points; default
  // tolerances: 4 voxels, 8 intervals, 1/64 of the field's range; the
  // uniform baseline at 0.5 voxel. Asserted on this hard signal: depths
  // increase, and no interval between two adaptive samples is longer than
  // the depth tolerance or changes the value by more than the range
  // tolerance (monotone pieces are cut at steps of it). The counts are
  // reported.
  const Grid<double> g = MarschnerLobbGrid(41);
  double lo, hi;
  ValueRange(g, lo, hi);
  const AdaptiveTolerances tol{ 4.0, 8, (hi - lo) / 64.0 };
  const std::vector<IndexRay> rays = RayBundle(40, 64);
  for (int patchCells : { 40, 20, 10 })
  {
    long hit = 0, adaptive = 0, uniform = 0, extrema = 0;
    SampleList s, u;
    for (const IndexRay& r : rays)
    {
      bool any = false;
      for (int pi = 0; pi < 40; pi += patchCells)
      {
        for (int pj = 0; pj < 40; pj += patchCells)
        {
          for (int pk = 0; pk < 40; pk += patchCells)
          {
            const PatchView<double> v{ g.Data.data() + g.Index(pi, pj, pk), g.Strides,
              { patchCells, patchCells, patchCells } };
            const IndexRay lr{ { r.origin[0] - pi, r.origin[1] - pj, r.origin[2] - pk },
              r.direction };
            s.clear();
            u.clear();
            apv::SampleAdaptive(v, lr, -kInf, kInf, tol, s);
            apv::SampleUniform(v, lr, -kInf, kInf, 0.5, u);
            adaptive += static_cast<long>(s.size());
            uniform += static_cast<long>(u.size());
            any = any || !s.empty();
            for (std::size_t i = 1; i < s.size(); ++i)
            {
              ASSERT_GT(s[i].depth, s[i - 1].depth);
              ASSERT_LE(s[i].depth - s[i - 1].depth, tol.Depth * (1.0 + 1e-12));
              ASSERT_LE(std::fabs(s[i].value - s[i - 1].value), tol.Range * (1.0 + 1e-9) + 1e-12)
                << "samples " << i - 1 << ", " << i << " of a ray in patch " << pi << " " << pj
                << " " << pk;
            }
            for (std::size_t i = 1; i + 1 < s.size(); ++i)
            {
              const double a = s[i].value - s[i - 1].value, b = s[i + 1].value - s[i].value;
              extrema += (a * b < 0) ? 1 : 0;
            }
          }
        }
      }
      hit += any ? 1 : 0;
    }
    std::cout << "Marschner-Lobb 41^3, patches of " << patchCells << "^3 cells, " << hit
              << " rays hitting (of " << rays.size() << "): adaptive " << adaptive << " samples ("
              << double(adaptive) / hit << " per ray, " << extrema << " at extrema), uniform(0.5) "
              << uniform << " (" << double(uniform) / hit << " per ray), ratio "
              << double(uniform) / adaptive << "\n";
    const std::string p = "patch" + std::to_string(patchCells) + "_";
    RecordProperty(p + "rays", static_cast<int>(hit));
    RecordProperty(p + "adaptive_samples", static_cast<int>(adaptive));
    RecordProperty(p + "uniform_samples", static_cast<int>(uniform));
  }
}

} // namespace

// ---------------------------------------------------------------------------
// The error-bounded criterion and the ray sampler

namespace
{
// A transfer function over [lo, hi] with a steep opacity band and a flat
// transparent range, so that the sensitivity differs across values.
apv::TransferFunctionTable BandTF(double lo, double hi)
{
  const int n = 64;
  std::vector<std::array<double, 3>> colors(n);
  std::vector<double> opacities(n);
  for (int k = 0; k < n; ++k)
  {
    const double x = k / double(n - 1);
    colors[k] = { x, 1.0 - x, 0.5 };
    opacities[k] = x < 0.3 ? 0.0 : (x < 0.6 ? 0.8 * (x - 0.3) : 0.05);
  }
  return apv::TransferFunctionTable(colors, opacities, lo, hi, 1.0);
}

// The largest departure of the true field from the chord between each pair
// of consecutive samples (dense, at 64 points per cell piece).
template <typename T>
long double WorstChordDeparture(const Grid<T>& g, const IndexRay& ray, const SampleList& s,
  std::size_t& segments, long double& largestSpan)
{
  long double worst = 0;
  for (std::size_t i = 0; i + 1 < s.size(); ++i)
  {
    if (!std::isfinite(s[i].value) || !std::isfinite(s[i + 1].value))
    {
      continue;
    }
    const long double a = s[i].depth, b = s[i + 1].depth;
    const std::vector<long double> cross = Crossings(g.Cells, ray, a, b);
    std::vector<long double> bounds{ a };
    bounds.insert(bounds.end(), cross.begin(), cross.end());
    bounds.push_back(b);
    for (std::size_t p = 0; p + 1 < bounds.size(); ++p)
    {
      for (int k = 0; k <= 64; ++k)
      {
        const long double t = bounds[p] + (bounds[p + 1] - bounds[p]) * k / 64;
        const long double chord = s[i].value + (s[i + 1].value - s[i].value) * (t - a) / (b - a);
        worst = std::max(worst, std::fabs(RefAt(g, ray, t) - chord));
      }
    }
    ++segments;
    largestSpan = std::max(largestSpan, b - a);
  }
  return worst;
}
}

// The defining property of the error criterion: between two kept samples,
// the field departs from their chord by at most Error / Sensitivity (the
// per-patch API bounds the sensitivity by the whole transfer function's).
// Not vacuous: intervals are merged across cells, and the bound is used.
TEST(PatchSampler, ErrorBoundHoldsBetweenKeptSamples)
{
  for (int field = 0; field < 2; ++field)
  {
    const Grid<double> g = field == 0 ? SmoothGrid({ 12, 10, 9 }) : RandomGrid(61, { 9, 8, 7 });
    double lo, hi;
    ValueRange(g, lo, hi);
    const apv::TransferFunctionTable tf = BandTF(lo, hi);
    const double sensitivity = tf.Sensitivity(lo, hi);
    // (On the random field a tolerance of 1e-3 needs more than the 64 parts
    // a cell may be cut into, where the bound is no longer kept: see
    // kMaxSubdivision.)
    const std::vector<double> errors =
      field == 0 ? std::vector<double>{ 1e-1, 1e-2, 1e-3 } : std::vector<double>{ 1e-1, 1e-2 };
    for (double error : errors)
    {
      AdaptiveTolerances tol{ 1e9, 1000, kInf };
      tol.TransferFunction = &tf;
      tol.Criterion = apv::MergeCriterion::ErrorBound;
      tol.Error = error;
      RayMaker maker(71 + field, g.Cells);
      long double worstRatio = 0;
      std::size_t segments = 0, cells = 0;
      long double largestSpan = 0;
      for (int n = 0; n < 2000; ++n)
      {
        const RayCase rc = maker.Next(n % NumRayKinds);
        const SampleList s = Adaptive(g, rc, tol);
        const long double worst = WorstChordDeparture(g, rc.Ray, s, segments, largestSpan);
        worstRatio = std::max(worstRatio, worst * sensitivity / error);
        long double t0, t1;
        if (s.size() >= 2 && RefClip(g.Cells, rc.Ray, rc.TMin, rc.TMax, t0, t1))
        {
          cells += Crossings(g.Cells, rc.Ray, t0, t1).size() + 1;
        }
        ASSERT_LE(worstRatio, 1.0 + 1e-9)
          << "field " << field << " error " << error << " ray " << n;
      }
      std::cout << "field " << field << " error " << error << ": " << segments << " segments for "
                << cells << " cells, longest " << static_cast<double>(largestSpan)
                << ", worst departure / bound " << static_cast<double>(worstRatio) << "\n";
      if (field == 0 && error >= 1e-1)
      {
        EXPECT_LT(segments, cells) << "intervals merged across cells";
      }
      EXPECT_GT(worstRatio, 0.05) << "the bound is used, not vacuous";
    }
  }
}

namespace
{
// The ray sampler over a whole volume cut into patches of `size` cells:
// the samples of every visible run, concatenated.
template <typename T>
SampleList SampleRay(const Grid<T>& g, int size, const apv::RaySettings& settings,
  const IndexRay& ray, double tMin, double tMax, apv::SamplerCounters* counters = nullptr)
{
  apv::PatchGrid patches(g.Cells, size);
  patches.ComputeStatistics(g.View());
  SampleList out;
  apv::RaySampler<T> sampler(g.View(), patches, settings, out);
  apv::RayAxes axes;
  if (!apv::PrepareRay(ray, axes))
  {
    return out;
  }
  sampler.BeginRay(axes);
  patches.Walk(axes, tMin, tMax,
    [&](std::size_t index, const apv::PatchBox& box, double a, double b)
    {
      sampler.SamplePatch(index, box, a, b);
      return true;
    });
  sampler.EndRun();
  if (counters)
  {
    *counters = sampler.GetCounters();
  }
  return out;
}
}

// Uniform sampling from sample to sample over patches of a run gives the
// samples of the cell-walking sampler over the whole volume (one patch):
// the same depths, values within rounding, and no sample on patch faces.
TEST(RaySampler, UniformRunsMatchTheCellWalkOverTheWholeVolume)
{
  const Grid<double> g = SmoothGrid({ 23, 17, 20 });
  RayMaker maker(81, g.Cells);
  apv::RaySettings settings;
  settings.Sampling = apv::SamplingMethod::Uniform;
  double worst = 0.0;
  int checked = 0;
  for (int n = 0; n < 3000; ++n)
  {
    const RayCase rc = maker.Next(n % NumRayKinds);
    settings.Step = 0.13 + 0.5 * maker.Unit();
    const SampleList whole = Uniform(g, rc, settings.Step);
    for (int size : { 4, 7 })
    {
      const SampleList runs = SampleRay(g, size, settings, rc.Ray, rc.TMin, rc.TMax);
      ASSERT_EQ(runs.size(), whole.size()) << "ray " << n << " patch size " << size;
      for (std::size_t i = 0; i < runs.size(); ++i)
      {
        ASSERT_EQ(runs[i].depth, whole[i].depth) << "ray " << n << " sample " << i;
        worst = std::max(worst, std::fabs(runs[i].value - whole[i].value));
      }
      checked += !runs.empty();
    }
  }
  EXPECT_LT(worst, 1e-12);
  EXPECT_GT(checked, 2000);
}

// Adaptive runs over patches give the samples of the per-patch sampler on
// the whole volume: patch faces are not samples of their own (paper
// criterion, whose merging does not depend on patches).
TEST(RaySampler, AdaptiveRunsMatchOnePatch)
{
  const Grid<double> g = RandomGrid(83, { 19, 13, 16 });
  RayMaker maker(85, g.Cells);
  apv::RaySettings settings;
  settings.Sampling = apv::SamplingMethod::Adaptive;
  settings.Tolerances = AdaptiveTolerances{ 3.0, 6, 0.2 };
  std::size_t mismatches = 0, rays = 0;
  for (int n = 0; n < 2000; ++n)
  {
    const RayCase rc = maker.Next(n % NumRayKinds);
    const SampleList whole = Adaptive(g, rc, settings.Tolerances);
    const SampleList runs = SampleRay(g, 5, settings, rc.Ray, rc.TMin, rc.TMax);
    rays += !whole.empty();
    bool same = runs.size() == whole.size();
    for (std::size_t i = 0; same && i < runs.size(); ++i)
    {
      same = runs[i].depth == whole[i].depth &&
        (runs[i].value == whole[i].value || std::fabs(runs[i].value - whole[i].value) <= 1e-12);
    }
    if (!same && mismatches == 0)
    {
      std::cout << "first mismatch, ray " << n << " kind " << rc.Kind << ": " << runs.size()
                << " against " << whole.size() << " samples\n";
      for (std::size_t i = 0; i < std::min(runs.size(), whole.size()); ++i)
      {
        if (runs[i].depth != whole[i].depth || runs[i].value != whole[i].value)
        {
          std::cout.precision(17);
          std::cout << "  sample " << i << ": " << runs[i].depth << " " << runs[i].value << " | "
                    << whole[i].depth << " " << whole[i].value << "\n";
        }
      }
    }
    mismatches += !same;
  }
  EXPECT_EQ(mismatches, 0u) << "of " << rays << " rays";
}

// A linear field: with the error criterion every patch is crossed as one
// piece, its cells not walked, and the samples are exact.
TEST(RaySampler, LinearPatchesAreCrossedWhole)
{
  const Grid<double> g = MakeGrid<double>(
    { 16, 16, 16 }, [](int i, int j, int k) { return 0.01 * i + 0.02 * j + 0.03 * k; });
  double lo, hi;
  ValueRange(g, lo, hi);
  const apv::TransferFunctionTable tf = BandTF(lo, hi);
  apv::RaySettings settings;
  settings.Tolerances = AdaptiveTolerances{ 1e9, 1000, kInf };
  settings.Tolerances.TransferFunction = &tf;
  settings.Tolerances.Criterion = apv::MergeCriterion::ErrorBound;
  settings.Tolerances.Error = 1e-6;
  const IndexRay ray{ { -1.0, 3.3, 2.2 }, { 0.9, 0.3, 0.31 } };
  apv::SamplerCounters counters;
  const SampleList s = SampleRay(g, 8, settings, ray, 0.0, 100.0, &counters);
  EXPECT_EQ(counters.Cells, 0u);
  EXPECT_EQ(counters.LinearPatches, counters.Patches);
  ASSERT_GE(s.size(), 2u);
  for (const Sample& x : s)
  {
    EXPECT_NEAR(x.value, static_cast<double>(RefAt(g, ray, x.depth)), 1e-12);
  }
  // One sample per patch crossed at most (and the entry): a linear ramp
  // needs nothing in between.
  EXPECT_LE(s.size(), counters.Patches + 1);
}

// Patches crossed from sample to sample (their cells not walked) keep the
// error criterion's bound: between two kept samples the field departs from
// their chord by at most Error / Sensitivity, the sensitivity over the
// field's values between them (which the patches' sensitivities bound).
// Not vacuous: at the loosest error most patches are stepped (at the
// tighter ones this field's curvature asks for the cell walk, which the
// same check covers), and the bound is approached.
TEST(RaySampler, SteppedPatchesKeepTheErrorBound)
{
  const Grid<double> g = SmoothGrid({ 24, 24, 24 });
  double lo, hi;
  ValueRange(g, lo, hi);
  const apv::TransferFunctionTable tf = BandTF(lo, hi);
  for (double error : { 3e-1, 3e-2, 3e-3 })
  {
    apv::RaySettings settings;
    settings.Tolerances = AdaptiveTolerances{ 4.0, 1000, kInf };
    settings.Tolerances.TransferFunction = &tf;
    settings.Tolerances.Criterion = apv::MergeCriterion::ErrorBound;
    settings.Tolerances.Error = error;
    RayMaker maker(87, g.Cells);
    apv::SamplerCounters total;
    long double worstRatio = 0;
    for (int n = 0; n < 1500; ++n)
    {
      const RayCase rc = maker.Next(n % NumRayKinds);
      apv::SamplerCounters counters;
      const SampleList s = SampleRay(g, 8, settings, rc.Ray, rc.TMin, rc.TMax, &counters);
      total.Cells += counters.Cells;
      total.Patches += counters.Patches;
      total.SteppedPatches += counters.SteppedPatches;
      for (std::size_t i = 0; i + 1 < s.size(); ++i)
      {
        const long double a = s[i].depth, b = s[i + 1].depth;
        long double worst = 0, vlo = s[i].value, vhi = s[i].value;
        for (int k = 1; k <= 256; ++k)
        {
          const long double t = a + (b - a) * k / 256;
          const long double v = RefAt(g, rc.Ray, t);
          const long double chord = s[i].value + (s[i + 1].value - s[i].value) * (t - a) / (b - a);
          worst = std::max(worst, std::fabs(v - chord));
          vlo = std::min(vlo, v);
          vhi = std::max(vhi, v);
        }
        const double sensitivity = tf.Sensitivity(double(vlo), double(vhi));
        worstRatio = std::max(worstRatio, worst * sensitivity / error);
      }
      ASSERT_LE(worstRatio, 1.0 + 1e-9) << "error " << error << " ray " << n;
    }
    std::cout << "error " << error << ": " << total.SteppedPatches << " of " << total.Patches
              << " patches stepped, " << total.Cells << " cells walked, worst departure / bound "
              << static_cast<double>(worstRatio) << "\n";
    if (error == 3e-1)
    {
      EXPECT_GT(total.SteppedPatches, total.Patches / 2);
    }
    EXPECT_GT(worstRatio, 0.05) << "error " << error;
  }
}
