// SPDX-License-Identifier: BSD-3-Clause
// Tests of RayCellCubic.h: both cubic forms against the trilinear interpolant
// evaluated independently (expanded eight-term sum, long double).
#include "RayCellCubic.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

namespace
{

using apv::CellValues;
using apv::Point3;
using LPoint = std::array<long double, 3>;

// The expanded form of ALGORITHM.md section 2, in long double: independent
// of the lerp cascade used by the code under test.
long double ReferenceTrilinear(const CellValues& s, const LPoint& p)
{
  const long double x = p[0], y = p[1], z = p[2];
  const long double X = 1.0L - x, Y = 1.0L - y, Z = 1.0L - z;
  return s[0] * X * Y * Z + s[1] * x * Y * Z + s[2] * X * y * Z + s[4] * X * Y * z +
    s[5] * x * Y * z + s[6] * X * y * z + s[3] * x * y * Z + s[7] * x * y * z;
}

double MaxAbs(const CellValues& s)
{
  double m = 0.0;
  for (double v : s)
  {
    m = std::max(m, std::fabs(v));
  }
  return m;
}

// Segment end points of the kinds the brief asks for: generic, on faces,
// axis-aligned, diagonal, grazing (down to 1e-12 long), nearly parallel to a
// face, through vertices, along edges, along faces, zero length.
struct SegmentGenerator
{
  std::mt19937_64 Rng;
  std::uniform_real_distribution<double> U01{ 0.0, 1.0 };

  explicit SegmentGenerator(unsigned seed)
    : Rng(seed)
  {
  }

  double Unit() { return this->U01(this->Rng); }
  int Bit() { return static_cast<int>(this->Rng() & 1u); }
  int Axis() { return static_cast<int>(this->Rng() % 3u); }
  Point3 Inside() { return { this->Unit(), this->Unit(), this->Unit() }; }
  Point3 OnFace()
  {
    Point3 p = this->Inside();
    p[this->Axis()] = this->Bit();
    return p;
  }
  Point3 Vertex() { return { double(this->Bit()), double(this->Bit()), double(this->Bit()) }; }
  Point3 RandomDirection()
  {
    std::normal_distribution<double> n;
    Point3 d{ n(this->Rng), n(this->Rng), n(this->Rng) };
    const double l = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (double& c : d)
    {
      c /= l;
    }
    return d;
  }
  // A point near p, moved by at most `len`, kept inside the cell.
  Point3 Near(const Point3& p, double len)
  {
    const Point3 d = this->RandomDirection();
    Point3 q;
    for (int a = 0; a < 3; ++a)
    {
      q[a] = std::min(1.0, std::max(0.0, p[a] + len * d[a]));
    }
    return q;
  }

  void Next(int kind, Point3& p0, Point3& p1)
  {
    switch (kind)
    {
      case 0: // generic
        p0 = this->Inside();
        p1 = this->Inside();
        break;
      case 1: // entry and exit on faces
        p0 = this->OnFace();
        p1 = this->OnFace();
        break;
      case 2: // axis-aligned
      {
        p0 = this->Inside();
        p1 = p0;
        const int a = this->Axis();
        p0[a] = this->Bit() ? 0.0 : this->Unit();
        p1[a] = this->Bit() ? 1.0 : this->Unit();
        break;
      }
      case 3: // diagonal, vertex to opposite vertex, sometimes perturbed
      {
        p0 = this->Vertex();
        for (int a = 0; a < 3; ++a)
        {
          p1[a] = 1.0 - p0[a];
        }
        if (this->Bit())
        {
          p1 = this->Near(p1, 1e-3 * this->Unit());
        }
        break;
      }
      case 4: // grazing: a very short segment, |x1 - x0| from 1e-12 to 1e-1
      {
        p0 = this->Bit() ? this->OnFace() : this->Inside();
        p1 = this->Near(p0, std::pow(10.0, -12.0 + 11.0 * this->Unit()));
        break;
      }
      case 5: // nearly parallel to a face: one tiny component
      {
        p0 = this->OnFace();
        p1 = this->Inside();
        const int a = this->Axis();
        const double tiny = std::pow(10.0, -12.0 + 6.0 * this->Unit());
        p1[a] = p0[a] + (p0[a] > 0.5 ? -tiny : tiny);
        break;
      }
      case 6: // through a vertex
        p0 = this->Vertex();
        p1 = this->Bit() ? this->Vertex() : this->OnFace();
        break;
      case 7: // along an edge
      {
        p0 = this->Vertex();
        p1 = p0;
        const int a = this->Axis();
        p0[a] = this->Unit();
        p1[a] = this->Unit();
        break;
      }
      case 8: // along a face
      {
        p0 = this->Inside();
        p1 = this->Inside();
        const int a = this->Axis();
        p0[a] = p1[a] = this->Bit();
        break;
      }
      default: // zero length
        p0 = this->Inside();
        p1 = p0;
        break;
    }
  }
};

constexpr int kKinds = 10;

// Checks both forms on `rays` random segments with `pointsPerRay` random
// points each (plus both ends), for vertex values produced by `makeValue`.
template <typename Value>
void CheckRandomRays(unsigned seed, int rays, int pointsPerRay, Value makeValue)
{
  SegmentGenerator gen(seed);
  double worstU = 0.0;
  double worstPaper = 0.0;
  for (int r = 0; r < rays; ++r)
  {
    CellValues s;
    // Value scales from 1e-30 to 1e30, and offset data (large mean, small
    // variation), so that "relative to max |s_ijk|" is exercised.
    const double scale = std::pow(10.0, -30.0 + 60.0 * gen.Unit());
    const double offset = (r % 7 == 0) ? 1e3 * scale : 0.0;
    for (double& v : s)
    {
      v = makeValue(gen, scale, offset);
    }
    const double ref = MaxAbs(s);
    ASSERT_GT(ref, 0.0);

    Point3 p0, p1;
    gen.Next(r % kKinds, p0, p1);
    const apv::Cubic cu = apv::RayCellCubicSegment(s, p0, p1);
    const apv::PaperCubic cp = apv::RayCellCubicPaper(s, p0, p1);

    for (int k = 0; k < pointsPerRay + 2; ++k)
    {
      const double u = k == 0 ? 0.0 : k == 1 ? 1.0 : gen.Unit();
      LPoint p;
      for (int a = 0; a < 3; ++a)
      {
        p[a] = static_cast<long double>(p0[a]) +
          static_cast<long double>(u) *
            (static_cast<long double>(p1[a]) - static_cast<long double>(p0[a]));
      }
      const long double exact = ReferenceTrilinear(s, p);

      const double eu = static_cast<double>(std::fabs(cu.Value(u) - exact)) / ref;
      const double t = cp.t0 + u * (cp.t1 - cp.t0);
      const double ep = static_cast<double>(std::fabs(cp.cubic.Value(t) - exact)) / ref;
      worstU = std::max(worstU, eu);
      worstPaper = std::max(worstPaper, ep);
      ASSERT_LE(eu, 1e-12) << "u-form, kind " << r % kKinds << " ray " << r << " u " << u;
      ASSERT_LE(ep, 1e-12) << "paper form, kind " << r % kKinds << " ray " << r << " u " << u;
    }
  }
  std::cout << "worst relative error: u-form " << worstU << ", paper form " << worstPaper << "\n";
}

TEST(RayCellCubic, TrilinearReproducesVertices)
{
  const CellValues s{ 1, 2, 3, 4, 5, 6, 7, 8 };
  for (int c = 0; c < 8; ++c)
  {
    EXPECT_EQ(apv::Trilinear(s, c & 1, (c >> 1) & 1, (c >> 2) & 1), s[c]);
  }
  EXPECT_DOUBLE_EQ(apv::Trilinear(s, 0.5, 0.5, 0.5), 4.5);
}

TEST(RayCellCubic, MatchesTrilinearOnRandomRaysDouble)
{
  CheckRandomRays(12345u, 100000, 4,
    [](SegmentGenerator& g, double scale, double offset)
    { return offset + scale * (2.0 * g.Unit() - 1.0); });
}

TEST(RayCellCubic, MatchesTrilinearOnRandomRaysFloatData)
{
  // Vertex values that come from a float array: rounded to float, then
  // processed in double like the sampler does.
  CheckRandomRays(54321u, 100000, 4,
    [](SegmentGenerator& g, double scale, double offset)
    {
      const float f = static_cast<float>(offset + scale * (2.0 * g.Unit() - 1.0));
      return static_cast<double>(f);
    });
}

TEST(RayCellCubic, KnownCubics)
{
  // s = xyz along the main diagonal is u^3.
  const CellValues xyz{ 0, 0, 0, 0, 0, 0, 0, 1 };
  const apv::Cubic c = apv::RayCellCubicSegment(xyz, { 0, 0, 0 }, { 1, 1, 1 });
  EXPECT_EQ(c.c0, 0.0);
  EXPECT_EQ(c.c1, 0.0);
  EXPECT_EQ(c.c2, 0.0);
  EXPECT_EQ(c.c3, 1.0);
  const apv::PaperCubic p = apv::RayCellCubicPaper(xyz, { 0, 0, 0 }, { 1, 1, 1 });
  EXPECT_NEAR(p.cubic.c0, 0.0, 1e-15);
  EXPECT_NEAR(p.cubic.c1, 0.0, 1e-15);
  EXPECT_NEAR(p.cubic.c2, 0.0, 1e-15);
  EXPECT_NEAR(p.cubic.c3, 1.0, 1e-15);

  // A constant cell gives exactly a constant, whatever the segment.
  CellValues k;
  k.fill(0.3);
  const apv::Cubic ck = apv::RayCellCubicSegment(k, { 0.1, 0.7, 0.2 }, { 0.9, 0.3, 1.0 });
  EXPECT_EQ(ck.c0, 0.3);
  EXPECT_EQ(ck.c1, 0.0);
  EXPECT_EQ(ck.c2, 0.0);
  EXPECT_EQ(ck.c3, 0.0);

  // s = x along x is linear in the u-form and the identity in the paper's.
  const CellValues x{ 0, 1, 0, 1, 0, 1, 0, 1 };
  const apv::Cubic cx = apv::RayCellCubicSegment(x, { 0.25, 0.5, 0.5 }, { 0.75, 0.5, 0.5 });
  EXPECT_EQ(cx.c0, 0.25);
  EXPECT_EQ(cx.c1, 0.5);
  EXPECT_EQ(cx.c2, 0.0);
  EXPECT_EQ(cx.c3, 0.0);
}

TEST(RayCellCubic, PaperFormChoosesDominantAxis)
{
  const CellValues s{ 1, -2, 3, 0.5, -1, 2, 7, -3 };
  const Point3 p0{ 0.5, 0.5, 0.5 };
  for (int a = 0; a < 3; ++a)
  {
    Point3 p1{ 0.6, 0.4, 0.55 };
    p1[a] = a == 1 ? 0.0 : 1.0; // the largest displacement, in either direction
    const apv::PaperCubic p = apv::RayCellCubicPaper(s, p0, p1);
    EXPECT_EQ(p.axis, a);
    EXPECT_EQ(p.t0, p0[a]);
    EXPECT_EQ(p.t1, p1[a]);
  }
  // A segment with an extent of 1e-300 along z only: still the z axis, and
  // finite coefficients.
  const apv::PaperCubic g = apv::RayCellCubicPaper(s, { 0.3, 0.3, 0.0 }, { 0.3, 0.3, 1e-300 });
  EXPECT_EQ(g.axis, 2);
  EXPECT_TRUE(std::isfinite(g.cubic.c0) && std::isfinite(g.cubic.c1) && std::isfinite(g.cubic.c2) &&
    std::isfinite(g.cubic.c3));
  EXPECT_NEAR(g.cubic.Value(1e-300), apv::Trilinear(s, 0.3, 0.3, 0.0), 1e-14);
}

TEST(RayCellCubic, ZeroLengthSegment)
{
  const CellValues s{ 1, -2, 3, 0.5, -1, 2, 7, -3 };
  const Point3 p{ 0.2, 0.9, 0.4 };
  const double v = apv::Trilinear(s, p[0], p[1], p[2]);
  const apv::Cubic c = apv::RayCellCubicSegment(s, p, p);
  EXPECT_DOUBLE_EQ(c.Value(0.0), v);
  EXPECT_EQ(c.c1, 0.0);
  EXPECT_EQ(c.c2, 0.0);
  EXPECT_EQ(c.c3, 0.0);
  const apv::PaperCubic q = apv::RayCellCubicPaper(s, p, p);
  EXPECT_EQ(q.t0, q.t1);
  EXPECT_DOUBLE_EQ(q.cubic.Value(q.t0), v);
  EXPECT_EQ(q.cubic.c1, 0.0);
}

} // namespace
