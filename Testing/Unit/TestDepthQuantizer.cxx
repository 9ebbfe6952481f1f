// SPDX-License-Identifier: BSD-3-Clause
// Tests of the depth quantization (Eq. 6 and Eq. 7), of its improved mode,
// and of what both do to a segment split into many pieces.
#include "Compositor.h"
#include "DepthQuantizer.h"
#include "PreintegrationReference.h"
#include "PreintegrationTable.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace
{

using apv::DepthQuantizer;
using apv::DepthQuantizerMode;
using apv::DepthQuantizerParameters;

const double NaN = std::numeric_limits<double>::quiet_NaN();
const double Inf = std::numeric_limits<double>::infinity();

// Eq. 6 evaluated independently in long double, for depths not within a
// relative 1e-9 of a bound.
int Eq6(long double depth, long double u, int s, long double p, int q)
{
  if (depth > std::pow(u, -s))
  {
    return std::max(0, static_cast<int>(std::floor(-std::log(depth) / std::log(u))));
  }
  if (depth <= std::pow(u, -s) * std::pow(p, s + 1 - q))
  {
    return q - 1;
  }
  return s + static_cast<int>(std::floor(-std::log(depth * std::pow(u, s)) / std::log(p)));
}

TEST(DepthQuantizer, PaperSliceIndexTable)
{
  const DepthQuantizer dq(DepthQuantizerMode::Paper);
  ASSERT_EQ(dq.GetNumberOfSlices(), 64);
  // B_63 = 2^-3 (9/10)^60, the bound of the last slice.
  const double b63 = dq.SliceUpperBound(63);
  EXPECT_NEAR(b63, 0.125 * std::pow(0.9L, 60), 1e-18);
  EXPECT_GT(b63, 2.246e-4);
  EXPECT_LT(b63, 2.247e-4);
  struct Row
  {
    double D;
    int R;
  };
  const Row rows[] = {
    { 2.0, 0 }, // longer than the normalisation length: slice 0
    { Inf, 0 },
    { 1.0, 0 }, // boundary 1 = u^0: (1/2, 1] is slice 0
    { 0.75, 0 },
    { std::nextafter(0.5, 1.0), 0 },
    { 0.5, 1 }, // boundary 1/2: floor(-log2 D) = 1
    { 0.3, 1 },
    { std::nextafter(0.25, 1.0), 1 },
    { 0.25, 2 },
    { std::nextafter(0.125, 1.0), 2 },
    { 0.125, 3 }, // boundary 1/8 = u^-s: not > u^-s, third case, r = 3
    { 0.12, 3 },
    { 0.1126, 3 }, // B_4 = 0.1125
    { 0.1124, 4 },
    { 0.01, 26 }, // 3 + floor(-log(0.08) / log(10/9)) = 3 + 23
    { 2.247e-4, 62 },
    { std::nextafter(b63, 1.0), 62 },
    { b63, 63 }, // boundary: second case
    { 2.246e-4, 63 },
    { 1.12e-4, 63 },
    { 1e-300, 63 },
    { 0.0, 63 },
    { -1.0, 63 },
    { NaN, 63 },
  };
  for (const Row& row : rows)
  {
    EXPECT_EQ(dq.SliceIndex(row.D), row.R) << "D = " << row.D;
  }
  EXPECT_EQ(Eq6(0.01L, 2.0L, 3, 10.0L / 9.0L, 64), 26);
}

TEST(DepthQuantizer, PaperSliceDepthsAreEq7)
{
  const DepthQuantizer dq(DepthQuantizerMode::Paper);
  EXPECT_DOUBLE_EQ(dq.SliceDepth(0), 0.75);
  EXPECT_DOUBLE_EQ(dq.SliceDepth(1), 0.375);
  EXPECT_DOUBLE_EQ(dq.SliceDepth(2), 0.1875);
  for (int r = 3; r < 63; ++r)
  {
    const long double expected = 0.125L * (std::pow(0.9L, r - 3) + std::pow(0.9L, r - 2)) / 2.0L;
    EXPECT_NEAR(dq.SliceDepth(r) / expected, 1.0L, 1e-14) << r;
  }
  EXPECT_NEAR(dq.SliceDepth(63) / (0.125L * std::pow(0.9L, 60) / 2.0L), 1.0L, 1e-14);
  EXPECT_NEAR(dq.SliceDepth(63), 1.1232e-4, 1e-8);
  // Each D_r lies in its own slice; depths decrease with r.
  for (int r = 0; r < 64; ++r)
  {
    EXPECT_EQ(dq.SliceIndex(dq.SliceDepth(r)), r);
    if (r > 0)
    {
      EXPECT_LT(dq.SliceDepth(r), dq.SliceDepth(r - 1));
    }
  }
}

// Floating point at the bounds: a depth equal to the stored bound B_r is in
// slice r, the next double above it in slice r - 1, for every r.
TEST(DepthQuantizer, BoundsAreExactInEveryParameterSet)
{
  DepthQuantizerParameters custom;
  custom.U = 3.0;
  custom.S = 2;
  custom.P = 1.5;
  custom.Q = 12;
  DepthQuantizerParameters noCoarse;
  noCoarse.S = 0;
  noCoarse.Q = 5;
  DepthQuantizerParameters noFine;
  noFine.S = 3;
  noFine.Q = 4;
  for (const DepthQuantizerParameters& params :
    { DepthQuantizerParameters{}, custom, noCoarse, noFine })
  {
    const DepthQuantizer dq(DepthQuantizerMode::Paper, params);
    for (int r = 1; r < params.Q; ++r)
    {
      const double b = dq.SliceUpperBound(r);
      EXPECT_EQ(dq.SliceIndex(b), r) << "r = " << r;
      EXPECT_EQ(dq.SliceIndex(std::nextafter(b, 2.0)), r - 1) << "r = " << r;
      EXPECT_LT(b, dq.SliceUpperBound(r - 1));
    }
    EXPECT_EQ(dq.SliceUpperBound(params.Q), 0.0);
    // Against Eq. 6 in long double, away from the bounds.
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> e(-12.0, 0.3);
    for (int t = 0; t < 20000; ++t)
    {
      const double depth = std::pow(10.0, e(rng));
      bool nearBound = false;
      for (int r = 0; r < params.Q; ++r)
      {
        nearBound |= std::fabs(depth / dq.SliceUpperBound(r) - 1.0) < 1e-9;
      }
      if (!nearBound)
      {
        ASSERT_EQ(dq.SliceIndex(depth), Eq6(depth, params.U, params.S, params.P, params.Q))
          << "D = " << depth;
      }
    }
  }
}

TEST(DepthQuantizer, RejectsBadParameters)
{
  auto expectInvalid = [](DepthQuantizerParameters p, const char* what)
  {
    try
    {
      DepthQuantizer dq(DepthQuantizerMode::Paper, p);
      ADD_FAILURE() << "accepted " << what;
    }
    catch (const std::invalid_argument& e)
    {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  DepthQuantizerParameters p;
  p.U = 1.0;
  expectInvalid(p, "U must");
  p = {};
  p.P = NaN;
  expectInvalid(p, "P must");
  p = {};
  p.S = -1;
  expectInvalid(p, "S must");
  p = {};
  p.Q = 3;
  expectInvalid(p, "Q must");
}

TEST(DepthQuantizer, ImprovedBlendIsLinearInLogDepth)
{
  const DepthQuantizer dq(DepthQuantizerMode::Improved);
  EXPECT_EQ(dq.GetMode(), DepthQuantizerMode::Improved);
  for (int r = 0; r + 1 < 64; ++r)
  {
    const double d0 = dq.SliceDepth(r), d1 = dq.SliceDepth(r + 1);
    const DepthQuantizer::Blend mid = dq.Interpolate(std::sqrt(d0 * d1));
    EXPECT_EQ(mid.Slice0, r);
    EXPECT_EQ(mid.Slice1, r + 1);
    EXPECT_NEAR(mid.Weight1, 0.5, 1e-9);
    const DepthQuantizer::Blend q = dq.Interpolate(std::pow(d0, 0.75) * std::pow(d1, 0.25));
    EXPECT_EQ(q.Slice0, r);
    EXPECT_NEAR(q.Weight1, 0.25, 1e-9);
    // At a slice depth the blend is that slice alone.
    const DepthQuantizer::Blend at = dq.Interpolate(d1);
    const int only = at.Weight1 > 0.5 ? at.Slice1 : at.Slice0;
    EXPECT_EQ(only, r + 1);
    EXPECT_NEAR(std::min(at.Weight1, 1.0 - at.Weight1), 0.0, 1e-12);
  }
  for (double big : { 0.75, 0.9, 1.0, 5.0, Inf })
  {
    const DepthQuantizer::Blend b = dq.Interpolate(big);
    EXPECT_EQ(b.Slice0, 0);
    EXPECT_EQ(b.Weight1, 0.0);
  }
  for (double small : { dq.SliceDepth(63), 1e-6, 0.0, -1.0, NaN })
  {
    const DepthQuantizer::Blend b = dq.Interpolate(small);
    EXPECT_EQ(b.Slice0, 63);
    EXPECT_EQ(b.Weight1, 0.0);
  }
}

// ---------------------------------------------------------------------------
// Splitting a segment
// ---------------------------------------------------------------------------

// One segment [0, length] from value s0 to s1, cut into `pieces` segments
// with linearly interpolated values, composited front to back.
std::array<double, 4> CompositeSplit(
  const apv::Compositor& compositor, double s0, double s1, double length, int pieces)
{
  apv::SampleList samples;
  for (int k = 0; k <= pieces; ++k)
  {
    const double f = static_cast<double>(k) / pieces;
    samples.push_back({ 10.0 + length * f, s0 + (s1 - s0) * f });
  }
  apv::RayAccumulator acc;
  compositor.Composite(samples, acc);
  return acc.RGBA;
}

double MaxAbsDiff(const std::array<double, 4>& a, const std::array<double, 4>& b)
{
  double m = 0.0;
  for (int c = 0; c < 4; ++c)
  {
    m = std::max(m, std::fabs(a[c] - b[c]));
  }
  return m;
}

struct Variant
{
  const char* Name;
  apv::PreintegrationMode Integration;
  DepthQuantizerMode Depth;
  bool Fractional;
};

const Variant Variants[] = {
  { "improved", apv::PreintegrationMode::Accurate, DepthQuantizerMode::Improved, false },
  { "improved-fractional", apv::PreintegrationMode::Accurate, DepthQuantizerMode::Improved, true },
  { "improved-eq5", apv::PreintegrationMode::PaperEq5, DepthQuantizerMode::Improved, false },
  { "paper-depth-accurate", apv::PreintegrationMode::Accurate, DepthQuantizerMode::Paper, false },
  { "paper", apv::PreintegrationMode::PaperEq5, DepthQuantizerMode::Paper, false },
};

apv::PreintegrationSettings SettingsOf(const Variant& v, double normalisation)
{
  apv::PreintegrationSettings s;
  s.Integration = v.Integration;
  s.Quantizer = DepthQuantizer(v.Depth);
  s.FractionalIndex = v.Fractional;
  s.NormalisationLength = normalisation;
  return s;
}

apv::CompositorSettings NoTermination()
{
  apv::CompositorSettings c;
  c.TerminationOpacity = 2.0;
  return c;
}

TEST(DepthQuantizerSplit, ConstantSegmentChangesOnlyByRounding)
{
  const apvtest::RawTF raw = apvtest::RandomTF(64, 3u, 1.0);
  const apv::TransferFunctionTable tf = apvtest::MakeTF(raw);
  const double norm = 100.0;
  const int pieceCounts[] = { 2, 3, 7, 10, 100, 333, 1000 };
  for (const Variant& v : Variants)
  {
    apv::PreintegrationTable table;
    table.Build(tf, SettingsOf(v, norm), 0);
    const apv::Compositor compositor(table, NoTermination());
    double worst = 0.0;
    for (double s : { 0.0, 0.25, 0.4, 0.6125, 1.0 / 63.0 * 17.3, 1.0 })
    {
      for (double length : { 0.05, 1.0, 5.0, 50.0 })
      {
        const std::array<double, 4> whole = CompositeSplit(compositor, s, s, length, 1);
        for (int pieces : pieceCounts)
        {
          const double change = MaxAbsDiff(CompositeSplit(compositor, s, s, length, pieces), whole);
          worst = std::max(worst, change);
          if (v.Depth == DepthQuantizerMode::Improved)
          {
            ASSERT_LE(change, 1e-3)
              << v.Name << " s=" << s << " length=" << length << " pieces=" << pieces;
          }
        }
      }
    }
    RecordProperty(std::string(v.Name) + "_constant_split_max_change", std::to_string(worst));
    std::printf("[ constant split 2..1000 ] %-21s max |change| %.3g\n", v.Name, worst);
  }
}

// A linear ramp split into pieces, against the quadrature of the
// unquantized ramp. The quantized lookup snaps every piece's endpoints to
// entries, so its error grows with the pieces (endpoint quantization,
// once per piece); the fractional lookup keeps them, so splitting finely
// converges to the exact integral. Measured at 1000 pieces (2026-12-22):
// fractional 0.0026, 0.0009, 0.0023 on the three ramps; quantized 0.22,
// 0.12, 0.13. Asserted: fractional within 0.005 of the quadrature, and at
// most a fifth of the quantized error.
TEST(DepthQuantizerSplit, FractionalLookupConvergesWhenARampIsSplit)
{
  std::map<std::string, std::vector<double>> finestError; // per variant, per ramp
  const apvtest::RawTF raw = apvtest::RandomTF(64, 5u, 1.0);
  const apv::TransferFunctionTable tf = apvtest::MakeTF(raw);
  const double norm = 100.0;
  struct Ramp
  {
    double S0, S1, Length;
  };
  const Ramp ramps[] = { { 0.2, 0.6, 3.0 }, { 0.61, 0.43, 0.7 }, { 0.05, 0.95, 20.0 } };
  const int pieceCounts[] = { 1, 2, 10, 100, 1000 };
  for (const Variant& v : Variants)
  {
    apv::PreintegrationTable table;
    table.Build(tf, SettingsOf(v, norm), 0);
    const apv::Compositor compositor(table, NoTermination());
    double worstChange = 0.0, worstError = 0.0;
    for (const Ramp& ramp : ramps)
    {
      const std::array<double, 4> exact = apvtest::ReferenceRamp(
        raw, tf.FractionalIndex(ramp.S0), tf.FractionalIndex(ramp.S1), ramp.Length);
      const std::array<double, 4> whole =
        CompositeSplit(compositor, ramp.S0, ramp.S1, ramp.Length, 1);
      std::printf(
        "[ ramp split ] %-21s ramp %.2f->%.2f L=%-4g:", v.Name, ramp.S0, ramp.S1, ramp.Length);
      for (int pieces : pieceCounts)
      {
        const std::array<double, 4> split =
          CompositeSplit(compositor, ramp.S0, ramp.S1, ramp.Length, pieces);
        const double change = MaxAbsDiff(split, whole);
        const double error = MaxAbsDiff(split, exact);
        worstChange = std::max(worstChange, change);
        worstError = std::max(worstError, error);
        std::printf("  N=%d change %.3g error %.3g;", pieces, change, error);
        for (double c : split)
        {
          ASSERT_TRUE(std::isfinite(c));
        }
        if (pieces == pieceCounts[std::size(pieceCounts) - 1])
        {
          finestError[v.Name].push_back(error);
        }
      }
      std::printf("\n");
    }
    RecordProperty(std::string(v.Name) + "_ramp_split_max_change", std::to_string(worstChange));
    RecordProperty(
      std::string(v.Name) + "_ramp_max_error_vs_quadrature", std::to_string(worstError));
  }
  const std::vector<double>& fractional = finestError.at("improved-fractional");
  const std::vector<double>& quantized = finestError.at("improved");
  ASSERT_EQ(fractional.size(), std::size(ramps));
  for (std::size_t r = 0; r < fractional.size(); ++r)
  {
    EXPECT_LE(fractional[r], 0.005) << "ramp " << r;
    EXPECT_LE(fractional[r], 0.2 * quantized[r]) << "ramp " << r;
  }
}

} // namespace
