// SPDX-License-Identifier: BSD-3-Clause
// Tests of the front-to-back compositor, preintegrated and post-classified.
#include "Compositor.h"
#include "FastMath.h"
#include "PreintegrationReference.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <iostream>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

namespace
{

using apv::CompositingMethod;
using apv::Compositor;
using apv::CompositorSettings;
using apv::DepthQuantizer;
using apv::DepthQuantizerMode;
using apv::PreintegrationMode;
using apv::PreintegrationSettings;
using apv::PreintegrationTable;
using apv::RayAccumulator;
using apv::Sample;
using apv::SampleList;
using apv::TransferFunctionTable;

const double NaN = std::numeric_limits<double>::quiet_NaN();
const double Inf = std::numeric_limits<double>::infinity();

CompositorSettings Threshold(double t)
{
  CompositorSettings s;
  s.TerminationOpacity = t;
  return s;
}

PreintegrationSettings Improved(double norm, bool fractional)
{
  PreintegrationSettings s;
  s.Integration = PreintegrationMode::Accurate;
  s.Quantizer = DepthQuantizer(DepthQuantizerMode::Improved);
  s.FractionalIndex = fractional;
  s.NormalisationLength = norm;
  return s;
}

TransferFunctionTable Uniform(int n, std::array<double, 3> color, double opacity, double unit,
  double smin = 0.0, double smax = 1.0)
{
  return TransferFunctionTable(std::vector<std::array<double, 3>>(n, color),
    std::vector<double>(n, opacity), smin, smax, unit);
}

// Samples at the given depths, values from f(depth).
template <typename F>
SampleList Samples(const std::vector<double>& depths, F f)
{
  SampleList s;
  for (double d : depths)
  {
    s.push_back({ d, f(d) });
  }
  return s;
}

std::vector<double> RandomDepths(double t0, double t1, int cuts, unsigned seed)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(t0, t1);
  std::vector<double> d{ t0, t1 };
  for (int k = 0; k < cuts; ++k)
  {
    d.push_back(u(rng));
  }
  std::sort(d.begin(), d.end());
  d.erase(std::unique(d.begin(), d.end()), d.end());
  return d;
}

// A table, a post-classification compositor and the improved-mode ones.
struct Rig
{
  explicit Rig(const TransferFunctionTable& tf, double norm, CompositorSettings cs = Threshold(2))
    : TF(tf)
  {
    this->Quantized.Build(this->TF, Improved(norm, false), 1);
    this->Fractional.Build(this->TF, Improved(norm, true), 1);
    this->Compositors.emplace_back(this->Quantized, cs);
    this->Compositors.emplace_back(this->Fractional, cs);
    this->Compositors.emplace_back(this->TF, cs);
  }
  Rig(const Rig&) = delete; // the compositors point into it
  TransferFunctionTable TF;
  PreintegrationTable Quantized, Fractional;
  std::vector<Compositor> Compositors;
};

TEST(Compositor, ConstantMediumMatchesTheAnalyticSolution)
{
  const std::array<double, 3> color{ 0.2, 0.5, 0.9 };
  const double opacity = 0.3, unit = 2.0;
  const double tau = -std::log(1.0 - opacity) / unit;
  Rig rig(Uniform(16, color, opacity, unit), 50.0);
  for (const Compositor& compositor : rig.Compositors)
  {
    for (double length : { 1e-6, 0.01, 1.0, 10.0, 49.0 })
    {
      for (int cuts : { 0, 1, 5, 100 })
      {
        RayAccumulator acc;
        compositor.Composite(Samples(RandomDepths(3.0, 3.0 + length, cuts, 9u),
                               [](double d) { return 0.1 + 0.01 * std::sin(d); }),
          acc);
        const double alpha = -std::expm1(-tau * length);
        EXPECT_NEAR(acc.RGBA[3], alpha, 2e-6 * alpha + 1e-7) << "length " << length;
        for (int c = 0; c < 3; ++c)
        {
          EXPECT_NEAR(acc.RGBA[c], color[c] * alpha, 2e-6 * alpha + 1e-7);
        }
        EXPECT_EQ(acc.FirstHitDepth, 3.0);
        EXPECT_FALSE(acc.Terminated);
      }
    }
  }
}

TEST(Compositor, EarlyTerminationStopsAndSaysSo)
{
  Rig rig(Uniform(8, { 1.0, 1.0, 1.0 }, 0.5, 1.0), 100.0, Threshold(0.99));
  SampleList ray;
  for (int k = 0; k <= 1000; ++k)
  {
    ray.push_back({ 0.1 * k, 0.5 });
  }
  // opacity 0.5 per unit distance: 0.99 after log2(100) = 6.64 units, the
  // 67th segment of 0.1.
  for (const Compositor& compositor : rig.Compositors)
  {
    EXPECT_EQ(compositor.GetSettings().TerminationOpacity, 0.99);
    RayAccumulator acc;
    EXPECT_TRUE(compositor.Composite(ray, acc));
    EXPECT_TRUE(acc.Terminated);
    EXPECT_GE(acc.RGBA[3], 0.99);
    EXPECT_LT(acc.RGBA[3], 0.991);
    EXPECT_EQ(acc.SamplesUsed, 68u);
    // Nothing more goes in once terminated.
    const RayAccumulator before = acc;
    EXPECT_TRUE(compositor.Composite(ray, acc));
    EXPECT_EQ(acc.RGBA, before.RGBA);
    EXPECT_EQ(acc.SamplesUsed, before.SamplesUsed);
  }
  // A threshold above 1 disables termination.
  const Compositor never(rig.TF, Threshold(Inf));
  RayAccumulator acc;
  EXPECT_FALSE(never.Composite(ray, acc));
  EXPECT_EQ(acc.SamplesUsed, ray.size());
  EXPECT_GT(acc.RGBA[3], 1.0 - 1e-12);
}

TEST(Compositor, NonFiniteSamplesAreGaps)
{
  const TransferFunctionTable tf = apvtest::MakeTF(apvtest::RandomTF(32, 17u, 1.0));
  Rig rig(tf, 20.0);
  const std::vector<double> depths = RandomDepths(1.0, 15.0, 40, 3u);
  SampleList ray = Samples(depths, [](double d) { return 0.5 + 0.45 * std::sin(d); });
  ray[5].value = NaN;
  ray[6].value = NaN;
  ray[20].value = Inf;
  ray[31].depth = NaN;
  // The same ray as separate packages around the gaps.
  const std::vector<SampleList> pieces{ SampleList(ray.begin(), ray.begin() + 5),
    SampleList(ray.begin() + 7, ray.begin() + 20), SampleList(ray.begin() + 21, ray.begin() + 31),
    SampleList(ray.begin() + 32, ray.end()) };
  for (const Compositor& compositor : rig.Compositors)
  {
    RayAccumulator withGaps, separate;
    compositor.Composite(ray, withGaps);
    for (const SampleList& p : pieces)
    {
      compositor.Composite(p, separate);
    }
    EXPECT_EQ(withGaps.RGBA, separate.RGBA);
    for (double c : withGaps.RGBA)
    {
      EXPECT_TRUE(std::isfinite(c));
    }
    EXPECT_EQ(withGaps.SamplesUsed, ray.size());
  }
  // A package of gaps only leaves the ray untouched.
  const SampleList gaps{ { 0.0, NaN }, { 1.0, 0.5 }, { 2.0, NaN } };
  RayAccumulator acc;
  rig.Compositors[0].Composite(gaps, acc);
  EXPECT_EQ(acc.RGBA, (std::array<double, 4>{ 0, 0, 0, 0 }));
  EXPECT_EQ(acc.FirstHitDepth, Inf);
}

TEST(Compositor, EmptyAndSingleSamplePackages)
{
  Rig rig(Uniform(4, { 1, 0, 0 }, 0.5, 1.0), 1.0);
  for (const Compositor& compositor : rig.Compositors)
  {
    RayAccumulator acc;
    EXPECT_FALSE(compositor.Composite(SampleList{}, acc));
    EXPECT_FALSE(compositor.Composite(nullptr, 0, acc));
    EXPECT_EQ(acc.SamplesUsed, 0u);
    EXPECT_FALSE(compositor.Composite(SampleList{ { 1.0, 0.5 } }, acc));
    EXPECT_EQ(acc.SamplesUsed, 1u);
    EXPECT_EQ(acc.RGBA, (std::array<double, 4>{ 0, 0, 0, 0 }));
    EXPECT_EQ(acc.FirstHitDepth, Inf);
    // Zero-length and reversed segments are empty too.
    EXPECT_FALSE(compositor.Composite(SampleList{ { 1.0, 0.5 }, { 1.0, 0.5 }, { 0.5, 0.5 } }, acc));
    EXPECT_EQ(acc.RGBA, (std::array<double, 4>{ 0, 0, 0, 0 }));
  }
}

// Splitting a package at a sample changes nothing (the segments are the
// same); compositing the parts apart and joining the fragments agrees up to
// rounding.
TEST(Compositor, SplittingPackagesIsAssociative)
{
  const TransferFunctionTable tf = apvtest::MakeTF(apvtest::RandomTF(64, 23u, 1.0));
  Rig rig(tf, 30.0);
  const SampleList ray = Samples(
    RandomDepths(0.0, 25.0, 60, 5u), [](double d) { return 0.5 + 0.5 * std::sin(0.7 * d); });
  for (const Compositor& compositor : rig.Compositors)
  {
    RayAccumulator whole;
    compositor.Composite(ray, whole);
    for (std::size_t cut : { std::size_t(1), std::size_t(17), std::size_t(40), ray.size() - 2 })
    {
      const SampleList front(ray.begin(), ray.begin() + cut + 1);
      const SampleList back(ray.begin() + cut, ray.end());
      RayAccumulator sequential;
      compositor.Composite(front, sequential);
      compositor.Composite(back, sequential);
      EXPECT_EQ(sequential.RGBA, whole.RGBA);
      EXPECT_EQ(sequential.FirstHitDepth, whole.FirstHitDepth);
      EXPECT_EQ(sequential.SamplesUsed, ray.size() + 1); // the shared sample twice

      RayAccumulator a, b;
      compositor.Composite(front, a);
      compositor.Composite(back, b);
      apv::CompositeBehind(a, b);
      for (int c = 0; c < 4; ++c)
      {
        EXPECT_NEAR(a.RGBA[c], whole.RGBA[c], 1e-12);
      }
      EXPECT_EQ(a.FirstHitDepth, whole.FirstHitDepth);
    }
  }
}

TEST(Compositor, OpaqueTransferFunctionSaturatesWithoutNaN)
{
  for (double threshold : { 0.99, Inf })
  {
    Rig rig(Uniform(8, { 0.3, 0.6, 0.9 }, 1.0, 1.0), 10.0, Threshold(threshold));
    for (const Compositor& compositor : rig.Compositors)
    {
      for (double length : { 0.5, 10.0, 1e6 })
      {
        RayAccumulator acc;
        compositor.Composite(
          Samples(RandomDepths(0.0, length, 30, 1u), [](double) { return 0.7; }), acc);
        for (double c : acc.RGBA)
        {
          EXPECT_TRUE(std::isfinite(c));
        }
        EXPECT_LE(acc.RGBA[3], 1.0);
        EXPECT_GE(acc.RGBA[3], length >= 10.0 ? 0.99 : 0.0);
        if (threshold == Inf && length >= 10.0)
        {
          EXPECT_GT(acc.RGBA[3], 1.0 - 1e-5);
          EXPECT_NEAR(acc.RGBA[2], 0.9 * acc.RGBA[3], 1e-6);
        }
      }
    }
  }
}

TEST(Compositor, HugeRangesAndTinySegmentsStayFinite)
{
  const apvtest::RawTF raw = apvtest::RandomTF(32, 29u, 1.0);
  const TransferFunctionTable tf(raw.Colors, raw.Opacities, -1e30, 1e30, 1.0);
  Rig rig(tf, 1e3);
  SampleList ray;
  double depth = 5.0;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 2000; ++k)
  {
    ray.push_back({ depth, 1e30 * u(rng) * (k % 3 == 0 ? 1.0 : 1e-3) });
    depth += k % 2 == 0 ? 1e-12 : (k % 5 == 0 ? 1e12 : 1e-6);
  }
  for (const Compositor& compositor : rig.Compositors)
  {
    RayAccumulator acc;
    compositor.Composite(ray, acc);
    for (double c : acc.RGBA)
    {
      EXPECT_TRUE(std::isfinite(c));
      EXPECT_GE(c, 0.0);
      EXPECT_LE(c, 1.0 + 1e-12);
    }
    // Tiny segments alone: finite and nearly transparent.
    RayAccumulator tiny;
    compositor.Composite(SampleList{ { 1.0, 1e30 }, { 1.0 + 1e-12, -1e30 } }, tiny);
    for (double c : tiny.RGBA)
    {
      EXPECT_TRUE(std::isfinite(c));
      EXPECT_LT(c, 1e-10);
    }
  }
}

// A near-constant segment whose value sits on an entry, its ends a hair to
// either side: its mean extinction is the entry's, not a difference of two
// large prefix integrals divided by 2e-11 (which was off by more than the
// extinction itself when the entries below are nearly opaque).
TEST(Compositor, ASegmentStraddlingAnEntryByAHairKeepsItsExtinction)
{
  const int n = 256;
  std::vector<double> opacities(n, 0.999999); // prefix integrals near 2700
  for (int k = 198; k <= 202; ++k)
  {
    opacities[k] = 0.01;
  }
  const TransferFunctionTable tf(
    std::vector<std::array<double, 3>>(n, { 1.0, 0.5, 0.25 }), opacities, 0.0, 255.0, 1.0);
  const double tau = tf.Extinction(200);
  for (double hair : { 1e-13, 1e-11, 1e-9 })
  {
    // The transfer function's own mean over the index interval.
    EXPECT_NEAR(tf.MeanExtinction(200.0 - hair, 200.0 + hair), tau, 1e-12) << hair;
    EXPECT_NEAR(tf.MeanExtinction(tf.Prepare(200.0 + hair), tf.Prepare(200.0 - hair)), tau, 1e-12);
  }
  Rig rig(tf, 100.0);
  const double length = 40.0;
  const double alpha = -std::expm1(-tau * length);
  for (const Compositor& compositor : rig.Compositors)
  {
    for (double hair : { 1e-13, 1e-11, 1e-9 })
    {
      for (double sign : { 1.0, -1.0 })
      {
        RayAccumulator acc;
        compositor.Composite(
          SampleList{ { 1.0, 200.0 - sign * hair }, { 1.0 + length, 200.0 + sign * hair } }, acc);
        EXPECT_NEAR(acc.RGBA[3], alpha, 2e-6) << "hair " << hair << " sign " << sign;
      }
    }
  }
}

TEST(Compositor, FirstHitIsTheFrontOfTheFirstNonTransparentSegment)
{
  // Entries 0..3 transparent, 4..7 not: the value crosses 4/7 at depth 2.
  std::vector<double> opacity{ 0, 0, 0, 0, 0.5, 0.5, 0.5, 0.5 };
  const TransferFunctionTable tf(
    std::vector<std::array<double, 3>>(8, { 1, 1, 1 }), opacity, 0.0, 7.0, 1.0);
  Rig rig(tf, 10.0);
  const SampleList ray{ { 0.0, 0.0 }, { 1.0, 1.0 }, { 1.5, 2.0 }, { 2.0, 3.0 }, { 3.0, 5.0 },
    { 4.0, 7.0 } };
  for (const Compositor& compositor : rig.Compositors)
  {
    RayAccumulator acc;
    compositor.Composite(ray, acc);
    EXPECT_GT(acc.RGBA[3], 0.0);
    if (compositor.GetMethod() == CompositingMethod::PostClassification)
    {
      EXPECT_EQ(acc.FirstHitDepth, 3.0); // classified at the front sample (value 5)
    }
    else
    {
      EXPECT_EQ(acc.FirstHitDepth, 2.0); // the ramp 3 -> 5 reaches the opaque entries
    }
  }
}

TEST(Compositor, PostClassificationIsVTKsFormula)
{
  const apvtest::RawTF raw = apvtest::RandomTF(16, 37u, 0.7);
  const TransferFunctionTable tf = apvtest::MakeTF(raw, -2.0, 2.0);
  const Compositor compositor(tf, Threshold(2.0));
  EXPECT_EQ(compositor.GetMethod(), CompositingMethod::PostClassification);
  const SampleList ray =
    Samples(RandomDepths(0.0, 6.0, 50, 13u), [](double d) { return 2.5 * std::sin(d); });
  RayAccumulator acc;
  compositor.Composite(ray, acc);
  std::array<double, 4> expected{ 0, 0, 0, 0 };
  for (std::size_t k = 0; k + 1 < ray.size(); ++k)
  {
    const double x = std::min(15.0, std::max(0.0, (ray[k].value + 2.0) / 4.0 * 15.0));
    const int i = std::min(14, static_cast<int>(x));
    const double f = x - i;
    const double o = raw.Opacities[i] + f * (raw.Opacities[i + 1] - raw.Opacities[i]);
    const double alpha = 1.0 - std::pow(1.0 - o, (ray[k + 1].depth - ray[k].depth) / 0.7);
    const double t = 1.0 - expected[3];
    for (int c = 0; c < 3; ++c)
    {
      expected[c] += t * alpha * (raw.Colors[i][c] + f * (raw.Colors[i + 1][c] - raw.Colors[i][c]));
    }
    expected[3] += t * alpha;
  }
  for (int c = 0; c < 4; ++c)
  {
    EXPECT_NEAR(acc.RGBA[c], expected[c], 1e-12);
  }
}

// With a smooth transfer function, a few preintegrated segments and very
// fine post-classification sampling converge to the same ray.
TEST(Compositor, PreintegratedAndFinePostClassificationAgree)
{
  std::vector<std::array<double, 3>> colors;
  std::vector<double> opacity;
  for (int k = 0; k < 64; ++k)
  {
    const double x = k / 63.0;
    colors.push_back({ x, 1.0 - x, 0.5 + 0.5 * std::sin(6.0 * x) });
    opacity.push_back(0.05 + 0.04 * std::cos(9.0 * x));
  }
  const TransferFunctionTable tf(colors, opacity, 0.0, 1.0, 1.0);
  Rig rig(tf, 20.0);
  auto value = [](double d) { return 0.5 + 0.4 * std::sin(0.4 * d); };
  RayAccumulator coarse;
  rig.Compositors[1].Composite(Samples(RandomDepths(0.0, 15.0, 40, 2u), value), coarse);
  std::vector<double> fine;
  for (int k = 0; k <= 200000; ++k)
  {
    fine.push_back(15.0 * k / 200000.0);
  }
  RayAccumulator reference;
  rig.Compositors[2].Composite(Samples(fine, value), reference);
  for (int c = 0; c < 4; ++c)
  {
    EXPECT_NEAR(coarse.RGBA[c], reference.RGBA[c], 2e-3) << c;
  }
}

TEST(Compositor, RejectsUnusableInput)
{
  PreintegrationTable unbuilt;
  EXPECT_THROW(Compositor c(unbuilt), std::invalid_argument);
  const TransferFunctionTable tf = Uniform(4, { 1, 1, 1 }, 0.5, 1.0);
  for (double bad : { 0.0, -1.0, NaN })
  {
    EXPECT_THROW(Compositor c(tf, Threshold(bad)), std::invalid_argument);
  }
  const TransferFunctionTable empty;
  EXPECT_THROW(Compositor c(empty), std::invalid_argument);
}

} // namespace

// The compositor's inline exponential against the library's, over the
// whole range it is used on (optical depths 0 to beyond underflow).
TEST(FastMath, ExpNonPositiveMatchesStdExp)
{
  double worst = 0.0;
  for (int k = 0; k <= 200000; ++k)
  {
    const double x = -750.0 * std::pow(k / 200000.0, 3.0);
    const double expected = std::exp(x);
    const double got = apv::ExpNonPositive(x);
    if (expected > 1e-300)
    {
      worst = std::max(worst, std::fabs(got - expected) / expected);
    }
    else
    {
      ASSERT_LE(got, 1e-300) << x;
    }
  }
  EXPECT_LT(worst, 1e-12);
  EXPECT_EQ(apv::ExpNonPositive(0.0), 1.0);
  EXPECT_EQ(apv::ExpNonPositive(-std::numeric_limits<double>::infinity()), 0.0);
  EXPECT_TRUE(std::isnan(apv::ExpNonPositive(std::numeric_limits<double>::quiet_NaN())));
  std::cout << "largest relative error of ExpNonPositive: " << worst << "\n";
}

TEST(FastMath, LogPositiveMatchesStdLog)
{
  double worst = 0.0;
  std::mt19937_64 random(5);
  std::uniform_real_distribution<double> exponent(-300.0, 300.0);
  for (int k = 0; k < 200000; ++k)
  {
    const double x = std::pow(10.0, exponent(random));
    worst = std::max(worst, std::fabs(apv::LogPositive(x) - std::log(x)));
  }
  for (double x : { 1.0, 2.0, 0.5, 1.4142135623730951, 1.4142135623730950, 1e-310, 5e-324 })
  {
    worst = std::max(worst, std::fabs(apv::LogPositive(x) - std::log(x)));
  }
  EXPECT_LT(worst, 1e-12);
  EXPECT_EQ(apv::LogPositive(1.0), 0.0);
  EXPECT_TRUE(std::isinf(apv::LogPositive(0.0)));
  EXPECT_TRUE(std::isnan(apv::LogPositive(-1.0)));
  std::cout << "largest absolute error of LogPositive: " << worst << "\n";
}

namespace
{
// A transfer function with colour and opacity varying over the range, and
// a transparent stretch, for comparisons between lookup paths.
TransferFunctionTable Varied(int n)
{
  std::vector<std::array<double, 3>> colors(n);
  std::vector<double> opacities(n);
  for (int k = 0; k < n; ++k)
  {
    const double x = k / double(n - 1);
    colors[k] = { x, 0.5 + 0.4 * std::sin(7.0 * x), 1.0 - x };
    opacities[k] = x < 0.2 ? 0.0 : 0.3 * x * x;
  }
  return TransferFunctionTable(colors, opacities, -1.0, 2.0, 0.7);
}
}

// A run that arrives in pieces (CompositeStream, patch by patch) gives,
// to the bit, the result of one Composite of the whole run, for every
// method, split anywhere, with gaps and early termination.
TEST(Compositor, StreamingIsOneCompositeToTheBit)
{
  const TransferFunctionTable tf = Varied(64);
  PreintegrationTable paper, quantized, fractional;
  PreintegrationSettings p = Improved(30.0, false);
  p.Quantizer = DepthQuantizer(DepthQuantizerMode::Paper);
  paper.Build(tf, p, 1);
  quantized.Build(tf, Improved(30.0, false), 1);
  fractional.Build(tf, Improved(30.0, true), 1);
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (double threshold : { 2.0, 0.9 })
  {
    const std::vector<Compositor> compositors = { Compositor(paper, Threshold(threshold)),
      Compositor(quantized, Threshold(threshold)), Compositor(fractional, Threshold(threshold)),
      Compositor(tf, Threshold(threshold)) };
    for (int run = 0; run < 300; ++run)
    {
      SampleList s = Samples(
        RandomDepths(0.0, 40.0, 60, 100 + run), [&](double) { return -1.2 + 3.4 * u(rng); });
      if (run % 3 == 0)
      {
        s[10 + run % 20].value = NaN; // a gap
      }
      for (const Compositor& c : compositors)
      {
        RayAccumulator whole;
        c.Composite(s, whole);
        RayAccumulator pieces;
        std::size_t at = 0;
        while (at < s.size() && !pieces.Terminated)
        {
          const std::size_t count = std::min(s.size() - at, std::size_t(1 + u(rng) * 9));
          c.CompositeStream(s.data() + at, count, pieces);
          at += count;
        }
        for (int ch = 0; ch < 4; ++ch)
        {
          ASSERT_EQ(pieces.RGBA[ch], whole.RGBA[ch]) << "run " << run << " channel " << ch;
        }
        ASSERT_EQ(pieces.FirstHitDepth, whole.FirstHitDepth);
        ASSERT_EQ(pieces.Terminated, whole.Terminated);
      }
    }
  }
}

// Segments of the fixed length (uniform sampling) composite through the
// pre-blended slice: the same as through the two depth slices, to float
// rounding, at lengths on and between the slices' depths.
TEST(Compositor, FixedLengthSliceMatchesTheTwoSliceBlend)
{
  const TransferFunctionTable tf = Varied(128);
  PreintegrationTable table;
  table.Build(tf, Improved(50.0, true), 1);
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u(-1.0, 2.0);
  double worst = 0.0;
  for (double step : { 0.05, 0.37, 1.0, 2.9 })
  {
    CompositorSettings fixed = Threshold(2);
    fixed.FixedLength = step;
    const Compositor withSlice(table, fixed);
    const Compositor without(table, Threshold(2));
    for (int run = 0; run < 200; ++run)
    {
      SampleList s;
      for (int k = 0; k < 40; ++k)
      {
        s.push_back({ k * step, u(rng) });
      }
      RayAccumulator a, b;
      withSlice.Composite(s, a);
      without.Composite(s, b);
      for (int ch = 0; ch < 4; ++ch)
      {
        worst = std::max(worst, std::fabs(a.RGBA[ch] - b.RGBA[ch]));
      }
    }
  }
  EXPECT_LT(worst, 1e-6);
  std::cout << "fixed-length slice against the two-slice blend: " << worst << "\n";
}
