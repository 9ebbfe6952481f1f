// SPDX-License-Identifier: BSD-3-Clause
// Histogram entropy (bits) and the calibrated sampling-cost estimate of a
// data patch, on fields whose answers are known.
#include "PatchEntropy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace
{

template <typename T>
apv::PatchView<T> Line(const std::vector<T>& values)
{
  return { values.data(), { 1, std::ptrdiff_t(values.size()), std::ptrdiff_t(values.size()) },
    { int(values.size()) - 1, 0, 0 } };
}

/// An n^3-cell patch of f(i, j, k).
template <typename F>
std::vector<float> Cube(int n, F f)
{
  std::vector<float> v;
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i)
        v.push_back(float(f(i, j, k)));
  return v;
}

apv::PatchView<float> CubeView(const std::vector<float>& v, int n)
{
  return { v.data(), { 1, n + 1, std::ptrdiff_t(n + 1) * (n + 1) }, { n, n, n } };
}

} // namespace

TEST(PatchEntropy, KnownHistograms)
{
  const std::vector<double> two{ 0.0, 1.0 };
  EXPECT_DOUBLE_EQ(apv::SummarisePatch(Line(two), { 0.0, 1.0, 2 }).Entropy, 1.0);
  const std::vector<double> four{ 0.1, 0.3, 0.6, 0.9 };
  EXPECT_DOUBLE_EQ(apv::SummarisePatch(Line(four), { 0.0, 1.0, 4 }).Entropy, 2.0);
  // p = 1/2, 1/4, 1/4: 1.5 bits.
  const std::vector<double> skew{ 0.1, 0.2, 0.6, 0.9 };
  EXPECT_DOUBLE_EQ(apv::SummarisePatch(Line(skew), { 0.0, 1.0, 4 }).Entropy, 1.5);
  // Every value of a byte in its own bin of 256: log2 256 = 8 bits, the
  // most there is.
  std::vector<unsigned char> bytes(256);
  for (int i = 0; i < 256; ++i)
    bytes[std::size_t(i)] = static_cast<unsigned char>(i);
  const apv::PatchSummary all = apv::SummarisePatch(Line(bytes), { 0.0, 255.0, 256 });
  EXPECT_DOUBLE_EQ(all.Entropy, 8.0);
  EXPECT_EQ(all.Minimum, 0.0);
  EXPECT_EQ(all.Maximum, 255.0);
  EXPECT_EQ(all.FiniteValues, 256u);
}

TEST(PatchEntropy, ConstantEmptyAndNonFinite)
{
  const std::vector<float> constant(27, 3.0f);
  const apv::PatchSummary c = apv::SummarisePatch(Line(constant), { 0.0, 10.0, 256 });
  EXPECT_EQ(c.Entropy, 0.0);
  EXPECT_FALSE(std::signbit(c.Entropy));
  // A constant variable: the global range has zero width.
  EXPECT_EQ(apv::SummarisePatch(Line(constant), { 3.0, 3.0, 256 }).Entropy, 0.0);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const std::vector<float> holes{ 0.1f, nan, 0.9f, inf, -inf };
  const apv::PatchSummary h = apv::SummarisePatch(Line(holes), { 0.0, 1.0, 2 });
  EXPECT_DOUBLE_EQ(h.Entropy, 1.0);
  EXPECT_EQ(h.FiniteValues, 2u);
  EXPECT_EQ(h.NonFiniteValues, 3u);
  const std::vector<float> none{ nan, nan };
  const apv::PatchSummary n = apv::SummarisePatch(Line(none), { 0.0, 1.0, 2 });
  EXPECT_EQ(n.Entropy, 0.0);
  EXPECT_TRUE(std::isnan(n.Minimum));
  EXPECT_EQ(n.FiniteValues, 0u);
  // Outside the bins' range: the end bins.
  const std::vector<double> outside{ -5.0, 5.0 };
  EXPECT_DOUBLE_EQ(apv::SummarisePatch(Line(outside), { 0.0, 1.0, 8 }).Entropy, 1.0);
}

TEST(PatchEntropy, BadBinsAreRefused)
{
  const std::vector<double> two{ 0.0, 1.0 };
  EXPECT_THROW(apv::SummarisePatch(Line(two), { 0.0, 1.0, 0 }), std::invalid_argument);
  EXPECT_THROW(apv::SummarisePatch(Line(two), { 1.0, 0.0, 4 }), std::invalid_argument);
  EXPECT_THROW(apv::SummarisePatch(Line(two), { 0.0, std::numeric_limits<double>::infinity(), 4 }),
    std::invalid_argument);
}

TEST(PatchCost, BusyPatchesCostMoreThanSmoothOnes)
{
  const int n = 16;
  const auto linear = Cube(n, [](int i, int j, int k) { return 0.01 * (i + j + k); });
  const auto busy = Cube(n,
    [](int i, int j, int k) { return std::sin(1.3 * i) * std::cos(1.1 * j) * std::sin(0.9 * k); });
  const apv::HistogramBins bins{ -1.0, 1.0, 256 };
  const double smooth = apv::AdaptiveSampleCount(CubeView(linear, n), bins, {});
  const double rough = apv::AdaptiveSampleCount(CubeView(busy, n), bins, {});
  EXPECT_GT(smooth, 0.0);
  EXPECT_GT(rough, 1.5 * smooth);
  // Twice the cells along one axis of the same field: about twice the cost.
  const auto wide = [&]
  {
    std::vector<float> v;
    for (int k = 0; k <= n; ++k)
      for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= 2 * n; ++i)
          v.push_back(float(std::sin(1.3 * i) * std::cos(1.1 * j) * std::sin(0.9 * k)));
    return v;
  }();
  const apv::PatchView<float> wideView{ wide.data(),
    { 1, 2 * n + 1, std::ptrdiff_t(2 * n + 1) * (n + 1) }, { 2 * n, n, n } };
  const double ratio = apv::AdaptiveSampleCount(wideView, bins, {}) / rough;
  EXPECT_GT(ratio, 1.6);
  EXPECT_LT(ratio, 2.4);
  // A flat patch (no cells along an axis) and bad rays.
  const std::vector<float> flat(9, 1.0f);
  const apv::PatchView<float> flatView{ flat.data(), { 1, 3, 9 }, { 2, 2, 0 } };
  EXPECT_EQ(apv::AdaptiveSampleCount(flatView, bins, {}), 0.0);
  EXPECT_THROW(
    apv::AdaptiveSampleCount(CubeView(linear, n), bins, { 0, 0.1 }), std::invalid_argument);
}
