// SPDX-License-Identifier: BSD-3-Clause
// Tests of TransferFunctionTable and PreintegrationTable; the accurate mode
// against an independent quadrature, the paper mode against Eq. 5 written out.
#include "PreintegrationReference.h"
#include "PreintegrationTable.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <ostream>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace
{

using apv::DepthQuantizer;
using apv::DepthQuantizerMode;
using apv::PreintegrationMode;
using apv::PreintegrationSettings;
using apv::PreintegrationTable;
using apv::RGBA;
using apv::TransferFunctionTable;
using apvtest::MakeTF;
using apvtest::RandomTF;
using apvtest::RawTF;
using apvtest::ReferenceRamp;

const double NaN = std::numeric_limits<double>::quiet_NaN();
const double Inf = std::numeric_limits<double>::infinity();

// Eq. 5 read literally, written out with the documented i = j convention.
std::array<double, 4> LiteralEq5(const RawTF& raw, int i, int j, double length)
{
  const int d = std::abs(j - i);
  const double exponent = length / (std::max(d, 1) * raw.Unit);
  std::array<double, 4> c{ 0.0, 0.0, 0.0, 0.0 };
  double transmittance = 1.0;
  const int step = j >= i ? 1 : -1;
  for (int k = i;; k += step)
  {
    const double abar = std::min(raw.Opacities[k], TransferFunctionTable::MaxOpacity);
    const double a = 1.0 - std::pow(1.0 - abar, exponent);
    for (int ch = 0; ch < 3; ++ch)
    {
      c[ch] += transmittance * a * raw.Colors[k][ch];
    }
    c[3] += transmittance * a;
    transmittance *= 1.0 - a;
    if (k == j)
    {
      break;
    }
  }
  return c;
}

PreintegrationSettings Settings(PreintegrationMode mode, double normalisation,
  DepthQuantizerMode depthMode = DepthQuantizerMode::Improved, bool fractional = false)
{
  PreintegrationSettings s;
  s.Integration = mode;
  s.Quantizer = DepthQuantizer(depthMode);
  s.NormalisationLength = normalisation;
  s.FractionalIndex = fractional;
  return s;
}

struct EntryPick
{
  int R, I, J;
};

// Random entries, with the diagonal, neighbours and the full range included.
std::vector<EntryPick> PickEntries(int n, int q, int count, unsigned seed)
{
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> ri(0, q - 1);
  std::uniform_int_distribution<int> ii(0, n - 1);
  std::vector<EntryPick> picks;
  for (int c = 0; c < count; ++c)
  {
    const int r = ri(rng);
    const int i = ii(rng);
    int j;
    switch (c % 5)
    {
      case 0:
        j = i;
        break;
      case 1:
        j = std::min(n - 1, i + 1);
        break;
      case 2:
        j = std::max(0, i - 1);
        break;
      default:
        j = ii(rng);
    }
    picks.push_back({ r, i, j });
  }
  picks.push_back({ 0, 0, n - 1 });
  picks.push_back({ 0, n - 1, 0 });
  picks.push_back({ q - 1, 0, n - 1 });
  picks.push_back({ q - 1, n - 1, 0 });
  return picks;
}

// ---------------------------------------------------------------------------
// TransferFunctionTable
// ---------------------------------------------------------------------------

std::vector<std::array<double, 3>> Grey(int n)
{
  return std::vector<std::array<double, 3>>(n, { 0.5, 0.5, 0.5 });
}

void ExpectInvalid(const std::function<void()>& f, const std::string& fragment)
{
  try
  {
    f();
    ADD_FAILURE() << "no exception, expected one mentioning \"" << fragment << "\"";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(TransferFunctionTable, RejectsBadInputWithAClearMessage)
{
  const auto g = Grey(4);
  const std::vector<double> o{ 0.0, 0.1, 0.2, 0.3 };
  ExpectInvalid([&] { TransferFunctionTable(Grey(3), o, 0, 1); }, "3 colours but 4 opacities");
  ExpectInvalid(
    [&] { TransferFunctionTable(Grey(1), std::vector<double>{ 0.5 }, 0, 1); }, "at least 2");
  ExpectInvalid([&] { TransferFunctionTable(g, o, NaN, 1); }, "not finite");
  ExpectInvalid([&] { TransferFunctionTable(g, o, 0, Inf); }, "not finite");
  ExpectInvalid([&] { TransferFunctionTable(g, o, 2, 1); }, "reversed");
  ExpectInvalid([&] { TransferFunctionTable(g, o, 0, 1, 0.0); }, "unitDistance");
  ExpectInvalid([&] { TransferFunctionTable(g, o, 0, 1, NaN); }, "unitDistance");
  ExpectInvalid([&] { TransferFunctionTable(g, { 0.0, 0.1, 1.5, 0.3 }, 0, 1); }, "entry 2");
  ExpectInvalid([&] { TransferFunctionTable(g, { 0.0, NaN, 0.2, 0.3 }, 0, 1); }, "entry 1");
  auto bad = g;
  bad[3][1] = -0.1;
  ExpectInvalid([&] { TransferFunctionTable(bad, o, 0, 1); }, "colour of entry 3");
  bad[3][1] = NaN;
  ExpectInvalid([&] { TransferFunctionTable(bad, o, 0, 1); }, "colour of entry 3");
}

TEST(TransferFunctionTable, MapsScalarsToIndices)
{
  const TransferFunctionTable tf(Grey(5), { 0, 0, 0, 0, 0 }, -1.0, 3.0); // step 1 per entry
  EXPECT_DOUBLE_EQ(tf.FractionalIndex(-1.0), 0.0);
  EXPECT_DOUBLE_EQ(tf.FractionalIndex(0.25), 1.25);
  EXPECT_DOUBLE_EQ(tf.FractionalIndex(3.0), 4.0);
  EXPECT_DOUBLE_EQ(tf.FractionalIndex(-7.0), 0.0); // clamped
  EXPECT_DOUBLE_EQ(tf.FractionalIndex(9.0), 4.0);
  EXPECT_DOUBLE_EQ(tf.FractionalIndex(Inf), 4.0);
  EXPECT_DOUBLE_EQ(tf.FractionalIndex(-Inf), 0.0);
  EXPECT_DOUBLE_EQ(tf.FractionalIndex(NaN), 0.0);
  EXPECT_EQ(tf.QuantizedIndex(0.25), 1);
  EXPECT_EQ(tf.QuantizedIndex(0.5), 2); // halves up
  EXPECT_EQ(tf.QuantizedIndex(0.49), 1);
  EXPECT_EQ(tf.QuantizedIndex(100.0), 4);
  EXPECT_EQ(tf.QuantizedIndex(-100.0), 0);
  EXPECT_EQ(tf.QuantizedIndex(NaN), 0);
}

TEST(TransferFunctionTable, DegenerateAndHugeRanges)
{
  // max == min: a step at min.
  const TransferFunctionTable step(Grey(3), { 0, 0, 0 }, 2.0, 2.0);
  EXPECT_DOUBLE_EQ(step.FractionalIndex(1.0), 0.0);
  EXPECT_DOUBLE_EQ(step.FractionalIndex(2.0), 0.0);
  EXPECT_DOUBLE_EQ(step.FractionalIndex(2.5), 2.0);
  // A range whose width overflows a double still maps finitely.
  const TransferFunctionTable wide(Grey(3), { 0, 0, 0 }, -1e308, 1e308);
  EXPECT_DOUBLE_EQ(wide.FractionalIndex(0.0), 1.0);
  EXPECT_DOUBLE_EQ(wide.FractionalIndex(1e308), 2.0);
  const TransferFunctionTable huge(Grey(3), { 0, 0, 0 }, -1e30, 1e30);
  EXPECT_DOUBLE_EQ(huge.FractionalIndex(5e29), 1.5);
}

TEST(TransferFunctionTable, ExtinctionAndItsExactMean)
{
  const TransferFunctionTable tf(Grey(4), { 0.0, 0.5, 1.0, 0.2 }, 0, 1, 2.0);
  EXPECT_DOUBLE_EQ(tf.Extinction(0), 0.0);
  EXPECT_DOUBLE_EQ(tf.Extinction(1), std::log(2.0) / 2.0);
  // Opaque entries are clamped: finite, 20 ln 2 per unit distance.
  EXPECT_NEAR(tf.Extinction(2), 20.0 * std::log(2.0) / 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(tf.Opacity(2), 1.0);
  // Exact means of the piecewise-linear extinction against a fine midpoint sum.
  auto numeric = [&](double x0, double x1)
  {
    const int steps = 200000;
    double sum = 0.0;
    for (int s = 0; s < steps; ++s)
    {
      sum += tf.ExtinctionAt(x0 + (s + 0.5) / steps * (x1 - x0));
    }
    return sum / steps;
  };
  for (auto [x0, x1] : std::vector<std::pair<double, double>>{
         { 0.0, 3.0 }, { 0.3, 2.7 }, { 2.9, 0.1 }, { 1.2, 1.7 }, { 1.5, 1.5 } })
  {
    const double expected = x0 == x1 ? tf.ExtinctionAt(x0) : numeric(x0, x1);
    EXPECT_NEAR(tf.MeanExtinction(x0, x1), expected, 1e-9) << x0 << " " << x1;
  }
  EXPECT_NEAR(tf.MeanExtinction(0, 3), numeric(0.0, 3.0), 1e-9);
  EXPECT_NEAR(tf.MeanExtinction(3, 1), numeric(1.0, 3.0), 1e-9);
  EXPECT_DOUBLE_EQ(tf.MeanExtinction(1, 1), tf.Extinction(1));
}

// ---------------------------------------------------------------------------
// Accurate mode against the quadrature
// ---------------------------------------------------------------------------

struct AccuracyCase
{
  int N;
  double Unit;
  double Normalisation;
  unsigned Seed;
  int Count;
};

class AccurateVsQuadrature : public ::testing::TestWithParam<AccuracyCase>
{
};

TEST_P(AccurateVsQuadrature, EntriesMatchWithin1e4)
{
  const AccuracyCase p = GetParam();
  const RawTF raw = RandomTF(p.N, p.Seed, p.Unit);
  const TransferFunctionTable tf = MakeTF(raw);
  // Both copies of the build kernel (the automatic one is the widest this
  // CPU runs; on a CPU without x86-64-v3 both are the baseline).
  for (PreintegrationTable::Kernel kernel :
    { PreintegrationTable::Kernel::Automatic, PreintegrationTable::Kernel::Baseline })
  {
    PreintegrationTable table;
    table.SetStoreEntries(true); // GetEntry/GetSlice
    table.SetKernel(kernel);
    table.Build(tf, Settings(PreintegrationMode::Accurate, p.Normalisation), 2);
    const DepthQuantizer& dq = table.GetSettings().Quantizer;
    double maxErr = 0.0;
    for (const EntryPick& e : PickEntries(p.N, table.GetNumberOfSlices(), p.Count, p.Seed + 7))
    {
      const double length = dq.SliceDepth(e.R) * p.Normalisation;
      const std::array<double, 4> ref = ReferenceRamp(raw, e.I, e.J, length);
      const RGBA got = table.GetEntry(e.R, e.I, e.J);
      for (int c = 0; c < 4; ++c)
      {
        const double err = std::fabs(got[c] - ref[c]);
        maxErr = std::max(maxErr, err);
        ASSERT_LE(err, 1e-4) << table.GetLastKernel() << " r=" << e.R << " i=" << e.I
                             << " j=" << e.J << " channel " << c << " table " << got[c]
                             << " quadrature " << ref[c];
      }
    }
    RecordProperty(std::string("max_abs_error_") + table.GetLastKernel(), std::to_string(maxErr));
    std::printf(
      "[ accurate vs quadrature ] n=%d unit=%g normalisation=%g kernel %s: max abs error %.3g\n",
      p.N, p.Unit, p.Normalisation, table.GetLastKernel(), maxErr);
  }
}

// The two copies of the build kernel compute the same numbers in different
// instruction orders (vectors of four doubles and fused multiply-adds in
// x86-64-v3): their entries, chroma and lookups agree to float rounding.
TEST(PreintegrationTable, BuildKernelsAgree)
{
  const TransferFunctionTable tf = MakeTF(RandomTF(96, 53u, 1.0));
  for (PreintegrationMode mode : { PreintegrationMode::PaperEq5, PreintegrationMode::Accurate })
  {
    for (double norm : { 1.0, 60.0, 443.0 })
    {
      PreintegrationTable automatic, baseline;
      automatic.SetStoreEntries(true);
      baseline.SetStoreEntries(true);
      baseline.SetKernel(PreintegrationTable::Kernel::Baseline);
      const PreintegrationSettings settings =
        Settings(mode, norm, DepthQuantizerMode::Improved, true);
      automatic.Build(tf, settings, 2);
      baseline.Build(tf, settings, 2);
      EXPECT_STREQ(baseline.GetLastKernel(), "baseline");
      const std::size_t size =
        static_cast<std::size_t>(automatic.GetNumberOfSlices()) * 96 * 96 * 4;
      double maxDiff = 0.0;
      for (std::size_t k = 0; k < size; ++k)
      {
        maxDiff = std::max(maxDiff,
          static_cast<double>(std::fabs(automatic.GetSlice(0)[k] - baseline.GetSlice(0)[k])));
      }
      EXPECT_LE(maxDiff, 2e-6) << automatic.GetLastKernel() << " norm " << norm;
      std::mt19937 rng(3);
      std::uniform_real_distribution<double> u(0.0, 1.0);
      double maxLookup = 0.0;
      for (int t = 0; t < 3000; ++t)
      {
        const double front = u(rng);
        const double back = u(rng);
        const double length = norm * std::pow(10.0, -5.0 * u(rng));
        const RGBA a = automatic.Lookup(front, back, length);
        const RGBA b = baseline.Lookup(front, back, length);
        for (int c = 0; c < 4; ++c)
        {
          maxLookup = std::max(maxLookup, static_cast<double>(std::fabs(a[c] - b[c])));
        }
      }
      EXPECT_LE(maxLookup, 2e-6) << automatic.GetLastKernel() << " norm " << norm;
      std::printf(
        "[ kernels ] %s against baseline, %s, normalisation %g: entries %.2g, lookups %.2g\n",
        automatic.GetLastKernel(), mode == PreintegrationMode::Accurate ? "accurate" : "paper",
        norm, maxDiff, maxLookup);
    }
  }
}

void PrintTo(const AccuracyCase& c, std::ostream* os)
{
  *os << "n=" << c.N << " unit=" << c.Unit << " normalisation=" << c.Normalisation;
}

std::string CaseName(const ::testing::TestParamInfo<AccuracyCase>& param)
{
  const AccuracyCase& p = param.param;
  return "n" + std::to_string(p.N) + "_unit" + std::to_string(static_cast<int>(10 * p.Unit)) +
    "tenths_normalisation" + std::to_string(static_cast<int>(p.Normalisation));
}

// Normalisation lengths from 1 (thin slabs, series branch) to 443 (a 256^3
// diagonal: thick, opaque bins and the asymptotic branch).
INSTANTIATE_TEST_SUITE_P(RandomTransferFunctions, AccurateVsQuadrature,
  ::testing::Values(AccuracyCase{ 32, 1.0, 20.0, 1u, 400 }, AccuracyCase{ 64, 1.0, 200.0, 2u, 300 },
    AccuracyCase{ 64, 0.5, 1.0, 3u, 300 }, AccuracyCase{ 256, 1.0, 443.0, 4u, 150 },
    AccuracyCase{ 256, 2.0, 5.0, 5u, 150 }),
  CaseName);

TEST(PreintegrationTableAccurate, OrderMattersAndSmoothRampsAreSymmetric)
{
  // A colour ramp under constant opacity: front colour dominates, so (i, j)
  // and (j, i) differ; the opacity is the same both ways.
  std::vector<std::array<double, 3>> colors;
  for (int k = 0; k < 16; ++k)
  {
    colors.push_back({ k / 15.0, 0.0, 1.0 - k / 15.0 });
  }
  const TransferFunctionTable tf(colors, std::vector<double>(16, 0.3), 0, 1);
  PreintegrationTable table;
  table.SetStoreEntries(true); // GetEntry/GetSlice
  table.Build(tf, Settings(PreintegrationMode::Accurate, 10.0), 1);
  const RGBA up = table.GetEntry(0, 0, 15);
  const RGBA down = table.GetEntry(0, 15, 0);
  EXPECT_NEAR(up[3], down[3], 1e-6);
  EXPECT_LT(up[0], down[0]); // ramp 0 -> 15 starts blue, red behind
  EXPECT_GT(up[2], down[2]);
}

TEST(PreintegrationTableAccurate, OpaqueAndTinyTablesStayFinite)
{
  for (double norm : { 1e-6, 1.0, 1e6 })
  {
    const TransferFunctionTable tf(Grey(2), { 1.0, 1.0 }, 0, 1, 1e-3);
    PreintegrationTable table;
    table.SetStoreEntries(true); // GetEntry/GetSlice
    table.Build(tf, Settings(PreintegrationMode::Accurate, norm), 1);
    for (int r = 0; r < table.GetNumberOfSlices(); ++r)
    {
      for (int i = 0; i < 2; ++i)
      {
        for (int j = 0; j < 2; ++j)
        {
          const RGBA e = table.GetEntry(r, i, j);
          for (float v : e)
          {
            ASSERT_TRUE(std::isfinite(v));
            ASSERT_GE(v, 0.0f);
            ASSERT_LE(v, 1.0f);
          }
        }
      }
    }
    if (norm >= 1.0)
    {
      EXPECT_GT(table.GetEntry(0, 0, 1)[3], 0.999f);
    }
  }
}

// ---------------------------------------------------------------------------
// Paper mode
// ---------------------------------------------------------------------------

// The block suffix/prefix machinery gives Eq. 5 exactly as written.
TEST(PreintegrationTablePaper, MatchesLiteralEq5)
{
  const RawTF raw = RandomTF(64, 11u, 1.0);
  const TransferFunctionTable tf = MakeTF(raw);
  PreintegrationTable table;
  table.SetStoreEntries(true); // GetEntry/GetSlice
  const double norm = 50.0;
  table.Build(tf, Settings(PreintegrationMode::PaperEq5, norm), 2);
  const DepthQuantizer& dq = table.GetSettings().Quantizer;
  for (const EntryPick& e : PickEntries(64, table.GetNumberOfSlices(), 2000, 12u))
  {
    const std::array<double, 4> ref = LiteralEq5(raw, e.I, e.J, dq.SliceDepth(e.R) * norm);
    const RGBA got = table.GetEntry(e.R, e.I, e.J);
    for (int c = 0; c < 4; ++c)
    {
      ASSERT_NEAR(got[c], ref[c], 2e-6) << "r=" << e.R << " i=" << e.I << " j=" << e.J;
    }
  }
}

// Not an assertion: how far the paper's Eq. 5 is from the exact integral.
// The paper's Eq. 5 against the accurate integral over a random transfer
// function: reported (how far the paper's table is from the exact one),
// and asserted where Eq. 5 is exact: a constant segment (i = j) is one
// term of thickness L, the exact answer, so the diagonal entries agree.
TEST(PreintegrationTablePaper, DistanceToAccurateAndExactDiagonal)
{
  for (double norm : { 1.0, 20.0, 443.0 })
  {
    const RawTF raw = RandomTF(256, 21u, 1.0);
    const TransferFunctionTable tf = MakeTF(raw);
    PreintegrationTable paper, accurate;
    paper.SetStoreEntries(true);    // GetEntry/GetSlice
    accurate.SetStoreEntries(true); // GetEntry/GetSlice
    paper.Build(tf, Settings(PreintegrationMode::PaperEq5, norm), 0);
    accurate.Build(tf, Settings(PreintegrationMode::Accurate, norm), 0);
    double maxDiff = 0.0, sumDiff = 0.0, maxAlpha = 0.0, sumAlpha = 0.0, maxDiagonal = 0.0;
    std::size_t count = 0;
    for (int r = 0; r < paper.GetNumberOfSlices(); ++r)
    {
      const float* a = paper.GetSlice(r);
      const float* b = accurate.GetSlice(r);
      for (int i = 0; i < 256; ++i)
      {
        for (int c = 0; c < 4; ++c)
        {
          const int k = 4 * (i * 256 + i) + c;
          maxDiagonal = std::max(maxDiagonal, std::fabs(static_cast<double>(a[k]) - b[k]));
        }
      }
      for (int k = 0; k < 256 * 256 * 4; ++k)
      {
        const double diff = std::fabs(static_cast<double>(a[k]) - b[k]);
        maxDiff = std::max(maxDiff, diff);
        sumDiff += diff;
        if (k % 4 == 3)
        {
          maxAlpha = std::max(maxAlpha, diff);
          sumAlpha += diff;
          ++count;
        }
      }
    }
    const std::string key = "normalisation_" + std::to_string(static_cast<int>(norm));
    RecordProperty(key + "_max_abs_diff", std::to_string(maxDiff));
    RecordProperty(key + "_mean_abs_diff", std::to_string(sumDiff / (4.0 * count)));
    RecordProperty(key + "_max_abs_diff_opacity", std::to_string(maxAlpha));
    RecordProperty(key + "_mean_abs_diff_opacity", std::to_string(sumAlpha / count));
    std::printf("[ paper vs accurate ] random TF n=256, normalisation %g: all channels max %.4f "
                "mean %.5f; opacity max %.4f mean %.5f\n",
      norm, maxDiff, sumDiff / (4.0 * count), maxAlpha, sumAlpha / count);
    std::printf("[ paper vs accurate ] normalisation %g: largest diagonal difference %.3g\n", norm,
      maxDiagonal);
    // Both are stored as floats; the accurate entries are about 1e-6 from a
    // fine quadrature.
    EXPECT_LE(maxDiagonal, 1e-5) << "normalisation " << norm;
    EXPECT_GT(maxAlpha, 0.01) << "the paper's off-diagonal entries are not the accurate ones";
  }
}

// ---------------------------------------------------------------------------
// Build, threads, rebuild checks, lookup
// ---------------------------------------------------------------------------

TEST(PreintegrationTable, ThreadCountDoesNotChangeTheTable)
{
  const TransferFunctionTable tf = MakeTF(RandomTF(64, 31u, 1.0));
  for (PreintegrationMode mode : { PreintegrationMode::PaperEq5, PreintegrationMode::Accurate })
  {
    PreintegrationTable one, two, five;
    one.SetStoreEntries(true);  // GetEntry/GetSlice
    two.SetStoreEntries(true);  // GetEntry/GetSlice
    five.SetStoreEntries(true); // GetEntry/GetSlice
    one.Build(tf, Settings(mode, 30.0), 1);
    two.Build(tf, Settings(mode, 30.0), 2);
    five.Build(tf, Settings(mode, 30.0), 5);
    const std::size_t size = static_cast<std::size_t>(one.GetNumberOfSlices()) * 64 * 64 * 4;
    EXPECT_TRUE(std::equal(one.GetSlice(0), one.GetSlice(0) + size, two.GetSlice(0)));
    EXPECT_TRUE(std::equal(one.GetSlice(0), one.GetSlice(0) + size, five.GetSlice(0)));
  }
}

// The improved lookup reads only the chroma table: it must not depend on
// the thread count, nor on whether the RGBA entries are kept as well, and
// the entries are kept exactly when asked for (always in the paper depth
// mode, whose lookup reads them). Sizes that leave a partial block of slices
// (q = 7) and a partial range of d (n = 77) are included.
TEST(PreintegrationTable, LookupsDoNotDependOnThreadsOrStoredEntries)
{
  apv::DepthQuantizerParameters params;
  params.Q = 7;
  for (int n : { 64, 77 })
  {
    const TransferFunctionTable tf = MakeTF(RandomTF(n, 37u, 1.0));
    for (PreintegrationMode mode : { PreintegrationMode::PaperEq5, PreintegrationMode::Accurate })
    {
      for (bool fractional : { false, true })
      {
        PreintegrationSettings settings =
          Settings(mode, 30.0, DepthQuantizerMode::Improved, fractional);
        settings.Quantizer = DepthQuantizer(DepthQuantizerMode::Improved, params);
        PreintegrationTable one, two, stored;
        stored.SetStoreEntries(true);
        one.Build(tf, settings, 1);
        two.Build(tf, settings, 2);
        stored.Build(tf, settings, 3);
        EXPECT_FALSE(one.HasEntries());
        EXPECT_TRUE(stored.HasEntries());
        EXPECT_FALSE(stored.NeedsRebuild(tf, settings));
        one.SetStoreEntries(true);
        EXPECT_TRUE(one.NeedsRebuild(tf, settings)); // entries wanted, not there
        std::mt19937 rng(n);
        std::uniform_real_distribution<double> u(0.0, 1.0);
        for (int t = 0; t < 2000; ++t)
        {
          const double front = u(rng);
          const double back = u(rng);
          const double length = 30.0 * std::pow(10.0, -5.0 * u(rng));
          const RGBA a = one.Lookup(front, back, length);
          const RGBA b = two.Lookup(front, back, length);
          const RGBA c = stored.Lookup(front, back, length);
          ASSERT_EQ(a, b) << "n " << n << " t " << t;
          ASSERT_EQ(a, c) << "n " << n << " t " << t;
        }
      }
    }
    PreintegrationSettings paperDepth =
      Settings(PreintegrationMode::Accurate, 30.0, DepthQuantizerMode::Paper);
    PreintegrationTable paper;
    paper.Build(tf, paperDepth, 2);
    EXPECT_TRUE(paper.HasEntries());
  }
}

// A moved-from table has lost its storage: it must say so, and a rebuild
// must allocate again (it used to keep the stale sizes and write nowhere).
TEST(PreintegrationTable, AMovedFromTableIsNotBuiltAndRebuildsCleanly)
{
  const TransferFunctionTable tf = MakeTF(RandomTF(24, 43u, 1.0));
  for (DepthQuantizerMode depth : { DepthQuantizerMode::Improved, DepthQuantizerMode::Paper })
  {
    const PreintegrationSettings settings = Settings(PreintegrationMode::Accurate, 10.0, depth);
    PreintegrationTable a;
    a.Build(tf, settings, 1);
    PreintegrationTable b(std::move(a));
    EXPECT_TRUE(b.IsBuilt());
    EXPECT_FALSE(a.IsBuilt()); // NOLINT(bugprone-use-after-move): what is tested
    EXPECT_TRUE(a.NeedsRebuild(tf, settings));
    a.Build(tf, settings, 1);
    ASSERT_TRUE(a.IsBuilt());
    for (double front : { 0.0, 0.2, 0.77 })
    {
      EXPECT_EQ(a.Lookup(front, 0.9, 0.3), b.Lookup(front, 0.9, 0.3));
    }
    PreintegrationTable c;
    c = std::move(b);
    EXPECT_FALSE(b.IsBuilt()); // NOLINT(bugprone-use-after-move)
    EXPECT_EQ(c.Lookup(0.2, 0.9, 0.3), a.Lookup(0.2, 0.9, 0.3));
  }
}

// The compositor's path (scalars prepared once, the depth blend kept while
// the length repeats) gives Lookup()'s result to the bit, also when the
// cache is stale in length only and when lengths repeat.
TEST(PreintegrationTable, PreparedLookupIsLookupToTheBit)
{
  const TransferFunctionTable tf = MakeTF(RandomTF(48, 47u, 1.0));
  PreintegrationTable table;
  table.Build(
    tf, Settings(PreintegrationMode::Accurate, 25.0, DepthQuantizerMode::Improved, true), 2);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.1, 1.1); // also outside the range
  PreintegrationTable::DepthBlendCache cache;
  double length = 0.5;
  for (int t = 0; t < 20000; ++t)
  {
    const double front = u(rng);
    const double back = t % 7 == 0 ? front : u(rng);
    if (t % 3 == 0)
    {
      length = 25.0 * std::pow(10.0, -6.0 * std::fabs(u(rng)));
    }
    const RGBA want = table.Lookup(front, back, length);
    const RGBA got = table.LookupPrepared(tf.Prepare(front), tf.Prepare(back), length, cache);
    ASSERT_EQ(want, got) << "t " << t << " front " << front << " back " << back << " length "
                         << length;
  }
}

TEST(PreintegrationTable, RecordsWhatItWasBuiltFrom)
{
  const RawTF raw = RandomTF(32, 41u, 1.0);
  const TransferFunctionTable tf = MakeTF(raw);
  const PreintegrationSettings settings = Settings(PreintegrationMode::Accurate, 10.0);
  PreintegrationTable table;
  EXPECT_TRUE(table.NeedsRebuild(tf, settings));
  EXPECT_FALSE(table.IsBuilt());
  table.Build(tf, settings, 1);
  EXPECT_TRUE(table.IsBuilt());
  EXPECT_FALSE(table.NeedsRebuild(tf, settings));
  EXPECT_TRUE(table.Matches(MakeTF(raw), settings)); // equal contents, other object
  EXPECT_EQ(table.GetNumberOfEntries(), 32);
  EXPECT_EQ(table.GetNumberOfSlices(), 64);

  RawTF changed = raw;
  changed.Colors[7][1] = 0.5 * changed.Colors[7][1] + 0.1;
  EXPECT_TRUE(table.NeedsRebuild(MakeTF(changed), settings));
  changed = raw;
  changed.Opacities[3] = 0.123;
  EXPECT_TRUE(table.NeedsRebuild(MakeTF(changed), settings));
  EXPECT_TRUE(table.NeedsRebuild(MakeTF(raw, 0.0, 2.0), settings)); // range
  changed = raw;
  changed.Unit = 2.0;
  EXPECT_TRUE(table.NeedsRebuild(MakeTF(changed), settings));
  EXPECT_TRUE(table.NeedsRebuild(MakeTF(RandomTF(33, 41u, 1.0)), settings)); // n

  PreintegrationSettings other = settings;
  other.NormalisationLength = 11.0;
  EXPECT_TRUE(table.NeedsRebuild(tf, other));
  other = settings;
  other.Integration = PreintegrationMode::PaperEq5;
  EXPECT_TRUE(table.NeedsRebuild(tf, other));
  other = settings;
  other.Quantizer = DepthQuantizer(DepthQuantizerMode::Paper);
  EXPECT_TRUE(table.NeedsRebuild(tf, other));
  other = settings;
  apv::DepthQuantizerParameters params;
  params.Q = 32;
  other.Quantizer = DepthQuantizer(DepthQuantizerMode::Improved, params);
  EXPECT_TRUE(table.NeedsRebuild(tf, other));
  other = settings;
  other.FractionalIndex = true;
  EXPECT_TRUE(table.NeedsRebuild(tf, other));

  // A rebuild with new inputs is recorded.
  table.Build(tf, other, 1);
  EXPECT_FALSE(table.NeedsRebuild(tf, other));
  EXPECT_TRUE(table.NeedsRebuild(tf, settings));
}

TEST(PreintegrationTable, RejectsBadSettings)
{
  const TransferFunctionTable tf = MakeTF(RandomTF(8, 1u, 1.0));
  PreintegrationTable table;
  for (double bad : { 0.0, -1.0, NaN, Inf })
  {
    ExpectInvalid(
      [&] { table.Build(tf, Settings(PreintegrationMode::Accurate, bad), 1); }, "Normalisation");
  }
  ExpectInvalid([&] { table.Build(TransferFunctionTable(), PreintegrationSettings(), 1); },
    "empty transfer function");
  EXPECT_FALSE(table.IsBuilt());
}

TEST(PreintegrationTable, PaperLookupIsTheQuantizedEntry)
{
  const TransferFunctionTable tf = MakeTF(RandomTF(32, 51u, 1.0), -3.0, 5.0);
  PreintegrationTable table;
  const double norm = 7.0;
  table.Build(tf, Settings(PreintegrationMode::Accurate, norm, DepthQuantizerMode::Paper), 1);
  const DepthQuantizer& dq = table.GetSettings().Quantizer;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> s(-4.0, 6.0), d(-10.0, 0.5);
  for (int t = 0; t < 1000; ++t)
  {
    const double front = s(rng), back = s(rng), length = norm * std::pow(10.0, d(rng));
    const RGBA got = table.Lookup(front, back, length);
    const RGBA want = table.GetEntry(
      dq.SliceIndex(length / norm), tf.QuantizedIndex(front), tf.QuantizedIndex(back));
    ASSERT_EQ(got, want);
  }
}

TEST(PreintegrationTable, ImprovedLookupReproducesEntriesAtSliceDepths)
{
  const TransferFunctionTable tf = MakeTF(RandomTF(32, 61u, 1.0));
  for (bool fractional : { false, true })
  {
    PreintegrationTable table;
    table.SetStoreEntries(true); // GetEntry/GetSlice
    const double norm = 40.0;
    table.Build(tf,
      Settings(PreintegrationMode::Accurate, norm, DepthQuantizerMode::Improved, fractional), 1);
    const DepthQuantizer& dq = table.GetSettings().Quantizer;
    for (int r = 0; r < table.GetNumberOfSlices(); r += 7)
    {
      for (int i = 0; i < 32; i += 3)
      {
        for (int j = 0; j < 32; j += 5)
        {
          // Scalars exactly at entries i and j (the range is [0, 1]).
          const RGBA got = table.Lookup(i / 31.0, j / 31.0, dq.SliceDepth(r) * norm);
          const RGBA want = table.GetEntry(r, i, j);
          for (int c = 0; c < 4; ++c)
          {
            ASSERT_NEAR(got[c], want[c], 2e-6 + 2e-5 * want[c])
              << "fractional " << fractional << " r=" << r << " i=" << i << " j=" << j;
          }
        }
      }
    }
  }
}

// The fractional lookup gives a constant segment exactly the colour and
// opacity interpolated at its value, and agrees with the quadrature of the
// unquantized ramp much better than the quantized lookup.
TEST(PreintegrationTable, FractionalLookupFollowsTheUnquantizedRamp)
{
  const RawTF raw = RandomTF(32, 71u, 1.0);
  const TransferFunctionTable tf = MakeTF(raw);
  PreintegrationTable table;
  const double norm = 20.0;
  table.Build(
    tf, Settings(PreintegrationMode::Accurate, norm, DepthQuantizerMode::Improved, true), 1);
  for (double s : { 0.0, 0.1234, 0.5, 0.77, 1.0 })
  {
    const double length = 0.3;
    const double x = tf.FractionalIndex(s);
    const RGBA got = table.Lookup(s, s, length);
    const double alpha = -std::expm1(-tf.ExtinctionAt(x) * length);
    const std::array<double, 3> c = tf.ColorAt(x);
    EXPECT_NEAR(got[3], alpha, 1e-6);
    for (int ch = 0; ch < 3; ++ch)
    {
      EXPECT_NEAR(got[ch], c[ch] * alpha, 1e-6);
    }
  }
  PreintegrationTable quantized;
  quantized.Build(tf, Settings(PreintegrationMode::Accurate, norm), 1);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double maxErr = 0.0, maxErrQuantized = 0.0;
  for (int t = 0; t < 300; ++t)
  {
    const double front = u(rng);
    const double back = std::min(1.0, std::max(0.0, front + 0.1 * (u(rng) - 0.5)));
    const double length = norm * std::pow(10.0, -4.0 * u(rng));
    const std::array<double, 4> ref =
      ReferenceRamp(raw, tf.FractionalIndex(front), tf.FractionalIndex(back), length);
    const RGBA got = table.Lookup(front, back, length);
    const RGBA gotQuantized = quantized.Lookup(front, back, length);
    for (int c = 0; c < 4; ++c)
    {
      maxErr = std::max(maxErr, std::fabs(got[c] - ref[c]));
      maxErrQuantized = std::max(maxErrQuantized, std::fabs(gotQuantized[c] - ref[c]));
    }
  }
  RecordProperty("fractional_lookup_max_abs_error", std::to_string(maxErr));
  RecordProperty("quantized_lookup_max_abs_error", std::to_string(maxErrQuantized));
  std::printf("[ lookup vs quadrature ] short random ramps, max abs error: fractional %.3g, "
              "quantized %.3g\n",
    maxErr, maxErrQuantized);
  EXPECT_LT(maxErr, maxErrQuantized);
}

} // namespace

// The O(1) sensitivity (sparse table) against a scan of the bins a range
// touches, on random transfer functions with transparent runs and steps.
TEST(TransferFunctionTable, SensitivityMatchesAScanOfTheBins)
{
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int table = 0; table < 40; ++table)
  {
    const int n = 2 + static_cast<int>(u(rng) * 300);
    std::vector<std::array<double, 3>> colors(n);
    std::vector<double> opacities(n);
    for (int k = 0; k < n; ++k)
    {
      colors[k] = { u(rng), u(rng), u(rng) };
      opacities[k] = u(rng) < 0.4 ? 0.0 : u(rng);
    }
    const double lo = -3.0, hi = 5.0;
    const TransferFunctionTable tf(colors, opacities, lo, hi, 0.5 + u(rng));
    const double perScalar = (n - 1) / (hi - lo);
    for (int q = 0; q < 300; ++q)
    {
      const double a = -4.0 + 10.0 * u(rng);
      const double b = a + (u(rng) < 0.2 ? 0.0 : 4.0 * u(rng) * u(rng));
      const double xa = tf.FractionalIndex(a), xb = tf.FractionalIndex(b);
      int first = std::min(static_cast<int>(xa), n - 2);
      int last = std::min(static_cast<int>(std::ceil(xb)) - 1, n - 2);
      last = std::max(last, first);
      double scan = 0.0;
      for (int k = first; k <= last; ++k)
      {
        const double t0 = tf.Extinction(k), t1 = tf.Extinction(k + 1);
        double m = std::fabs(t1 - t0);
        for (int c = 0; c < 3; ++c)
        {
          m = std::max(m, std::fabs(tf.Color(k + 1)[c] * t1 - tf.Color(k)[c] * t0));
        }
        scan = std::max(scan, m * perScalar);
      }
      ASSERT_NEAR(tf.Sensitivity(a, b), scan, 1e-12 * (1.0 + scan))
        << "table " << table << " [" << a << ", " << b << "]";
    }
  }
  // A degenerate range (a constant volume): a step at the value whose
  // steepness is unbounded across it, and nothing changes to either side.
  const TransferFunctionTable step({ { 1, 1, 1 }, { 1, 1, 1 } }, { 0.0, 0.5 }, 1.0, 1.0);
  EXPECT_TRUE(std::isinf(step.Sensitivity(0.0, 2.0)));
  EXPECT_TRUE(std::isinf(step.Sensitivity(0.5, 1.5)));
  EXPECT_EQ(step.Sensitivity(1.0, 1.0), 0.0); // the constant field itself
  EXPECT_EQ(step.Sensitivity(0.0, 1.0), 0.0);
  EXPECT_EQ(step.Sensitivity(1.5, 2.0), 0.0);
}

// The paper's parallel build: every process builds a contiguous range of
// slices, then the ranges are shared. Parts built apart and copied into one
// table are that table built whole, to the bit, in both depth modes (with
// q = 18, the last block holds two slices only).
TEST(PreintegrationTable, PartsBuiltApartAreTheWholeTable)
{
  const TransferFunctionTable tf = MakeTF(RandomTF(64, 11u, 1.0));
  for (DepthQuantizerMode depthMode : { DepthQuantizerMode::Paper, DepthQuantizerMode::Improved })
  {
    PreintegrationSettings settings = Settings(
      PreintegrationMode::Accurate, 60.0, depthMode, depthMode == DepthQuantizerMode::Improved);
    apv::DepthQuantizerParameters slices;
    slices.Q = 18;
    settings.Quantizer = DepthQuantizer(depthMode, slices);
    PreintegrationTable whole;
    whole.SetStoreEntries(true);
    whole.Build(tf, settings, 2);
    const int blocks = PreintegrationTable::NumberOfSliceBlocks(18);
    ASSERT_EQ(blocks, 5);
    for (int ranks : { 1, 2, 3, 5, 7 })
    {
      PreintegrationTable assembled;
      assembled.SetStoreEntries(true);
      for (int r = 0; r < ranks; ++r)
      {
        const PreintegrationTable::SliceBlocks part = PreintegrationTable::PartOf(r, ranks, blocks);
        PreintegrationTable mine;
        mine.SetStoreEntries(true);
        mine.BuildPart(tf, settings, 1, part);
        if (r == 0)
        {
          assembled.BuildPart(tf, settings, 1, { 0, 0 }); // storage only
        }
        const std::array<PreintegrationTable::Span, 2> from = mine.PartStorage(part);
        const std::array<PreintegrationTable::Span, 2> to = assembled.PartStorage(part);
        for (int k = 0; k < 2; ++k)
        {
          ASSERT_EQ(from[k].Count, to[k].Count);
          std::copy(from[k].Floats, from[k].Floats + from[k].Count, to[k].Floats);
        }
      }
      EXPECT_FALSE(assembled.IsBuilt());
      assembled.SetBuilt();
      ASSERT_TRUE(assembled.IsBuilt());
      const std::size_t size = std::size_t(18) * 64 * 64 * 4;
      EXPECT_EQ(0, std::memcmp(whole.GetSlice(0), assembled.GetSlice(0), size * sizeof(float)))
        << ranks << " parts";
      if (depthMode == DepthQuantizerMode::Improved)
      {
        EXPECT_EQ(0,
          std::memcmp(whole.GetChromaSlice(0), assembled.GetChromaSlice(0),
            apv::chroma::TableFloats(18, 64) * sizeof(float)))
          << ranks << " parts";
      }
    }
  }
  PreintegrationTable table;
  EXPECT_THROW(table.BuildPart(tf, Settings(PreintegrationMode::Accurate, 1.0), 1, { 3, 99 }),
    std::invalid_argument);
}

// Progress is reported on the calling thread only (VTK's progress events are
// not thread-safe), never goes back, ends at exactly 1, and leaves the table
// as a build without it makes it, bit for bit. A build long enough for
// several report intervals reports something in between.
TEST(PreintegrationTable, ProgressIsReportedOnTheCallingThreadAndChangesNothing)
{
  const TransferFunctionTable tf = MakeTF(RandomTF(384, 59u, 1.0));
  const PreintegrationSettings settings = Settings(PreintegrationMode::Accurate, 30.0);
  PreintegrationTable quiet, reported;
  quiet.SetStoreEntries(true);
  reported.SetStoreEntries(true);
  quiet.Build(tf, settings, 2);
  std::vector<double> values;
  bool otherThread = false;
  const std::thread::id caller = std::this_thread::get_id();
  const auto start = std::chrono::steady_clock::now();
  reported.Build(tf, settings, 2,
    [&](double done)
    {
      otherThread = otherThread || std::this_thread::get_id() != caller;
      values.push_back(done);
    });
  const double seconds =
    std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_FALSE(otherThread);
  ASSERT_FALSE(values.empty());
  EXPECT_EQ(values.back(), 1.0);
  EXPECT_TRUE(std::is_sorted(values.begin(), values.end()));
  EXPECT_GE(values.front(), 0.0);
  if (seconds > 4 * PreintegrationTable::ProgressIntervalSeconds)
  {
    EXPECT_GE(values.size(), 2u) << "a build of " << seconds << " s reported only its end";
  }
  const std::size_t size = std::size_t(quiet.GetNumberOfSlices()) * 384 * 384 * 4;
  EXPECT_EQ(0, std::memcmp(quiet.GetSlice(0), reported.GetSlice(0), size * sizeof(float)));
  EXPECT_EQ(0,
    std::memcmp(quiet.GetChromaSlice(0), reported.GetChromaSlice(0),
      apv::chroma::TableFloats(quiet.GetNumberOfSlices(), 384) * sizeof(float)));

  // A report that throws ends the build with its exception once the
  // workers are done (not std::terminate with threads still running).
  PreintegrationTable failing;
  EXPECT_THROW(failing.Build(tf, settings, 2,
                 [](double) { throw std::runtime_error("progress observer failed"); }),
    std::runtime_error);
}
