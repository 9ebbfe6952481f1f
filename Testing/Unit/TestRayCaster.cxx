// One ray through the whole core: patches, samplers, table, compositor.
#include "RayCaster.h"

#include <gtest/gtest.h>

#include <random>

#include <cmath>
#include <vector>

namespace
{
// A grey transfer function over [0, 1] whose opacity is `opacity` above
// `threshold` and 0 below.
apv::TransferFunctionTable StepTF(double threshold, double opacity, double unit)
{
  const int n = 64;
  std::vector<std::array<double, 3>> colors(n, { 0.8, 0.6, 0.4 });
  std::vector<double> opacities(n);
  for (int k = 0; k < n; ++k)
  {
    opacities[k] = k / double(n - 1) > threshold ? opacity : 0.0;
  }
  return apv::TransferFunctionTable(colors, opacities, 0.0, 1.0, unit);
}

struct Volume
{
  std::array<int, 3> Cells;
  std::vector<float> Values;
  apv::PatchView<float> View() const
  {
    return { Values.data(), { 1, Cells[0] + 1, std::ptrdiff_t(Cells[0] + 1) * (Cells[1] + 1) },
      Cells };
  }
};

Volume Constant(std::array<int, 3> cells, float value)
{
  return { cells,
    std::vector<float>(std::size_t(cells[0] + 1) * (cells[1] + 1) * (cells[2] + 1), value) };
}

apv::RayResult Trace(const Volume& volume, const apv::TransferFunctionTable& tf,
  apv::SamplingMethod method, double termination, int patchSize, const apv::IndexRay& ray,
  double length, apv::AdaptiveTolerances tolerances = { 4.0, 8, 1.0 / 64 }, double step = 0.5)
{
  apv::PatchGrid patches(volume.Cells, patchSize);
  patches.ComputeStatistics(volume.View());
  patches.ComputeVisibility([&](double lo, double hi) { return tf.RangeHasOpacity(lo, hi); });
  apv::PreintegrationSettings settings;
  settings.NormalisationLength = 100.0;
  apv::PreintegrationTable table;
  table.Build(tf, settings, 1);
  apv::CompositorSettings compositing;
  compositing.TerminationOpacity = termination;
  const apv::Compositor compositor(table, compositing);
  apv::RaySettings raySettings;
  raySettings.Sampling = method;
  raySettings.Step = step;
  raySettings.Tolerances = tolerances;
  const apv::VolumeScene<float> scene{ volume.View(), &patches, &compositor, raySettings };
  apv::RayCaster<float> caster(scene);
  return caster.Trace(ray, 0.0, length);
}
}

TEST(TransferFunctionTable, RangeHasOpacityLooksAtTheBracketingEntries)
{
  const apv::TransferFunctionTable tf = StepTF(0.5, 0.3, 1.0);
  EXPECT_FALSE(tf.RangeHasOpacity(0.0, 0.4));
  EXPECT_TRUE(tf.RangeHasOpacity(0.4, 0.6));
  EXPECT_TRUE(tf.RangeHasOpacity(0.9, 1.0));
  // Just below the first opaque entry: the piecewise-linear extinction is
  // already non-zero between the last transparent and the first opaque entry.
  EXPECT_TRUE(tf.RangeHasOpacity(0.5, 0.505));
}

// The O(1) query (prefix counts of opaque entries) against a scan of the
// bracketing entries, on random tables with runs of zero opacity, for ranges
// inside, across and outside the scalar range.
TEST(TransferFunctionTable, RangeHasOpacityMatchesAScanOfTheEntries)
{
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int table = 0; table < 50; ++table)
  {
    const int n = 2 + static_cast<int>(u(rng) * 40);
    std::vector<std::array<double, 3>> colors(n, { 0.5, 0.5, 0.5 });
    std::vector<double> opacities(n);
    for (int k = 0; k < n; ++k)
    {
      opacities[k] = u(rng) < 0.6 ? 0.0 : u(rng);
    }
    const apv::TransferFunctionTable tf(colors, opacities, -2.0, 3.0);
    for (int q = 0; q < 400; ++q)
    {
      double lo = -3.0 + 7.0 * u(rng);
      double hi = lo + (u(rng) < 0.3 ? 0.0 : 2.0 * u(rng) * u(rng));
      const double xlo = tf.FractionalIndex(lo);
      const double xhi = tf.FractionalIndex(hi);
      bool scan = false;
      for (int k = static_cast<int>(std::floor(xlo)); k <= static_cast<int>(std::ceil(xhi)); ++k)
      {
        scan = scan || opacities[k] > 0.0;
      }
      ASSERT_EQ(tf.RangeHasOpacity(lo, hi), scan)
        << "table " << table << " [" << lo << ", " << hi << "]";
    }
  }
  EXPECT_FALSE(apv::TransferFunctionTable().RangeHasOpacity(0.0, 1.0)); // no entries
}

TEST(RayCaster, ConstantMediumMatchesTheAnalyticOpacityForBothSamplers)
{
  const apv::TransferFunctionTable tf = StepTF(0.5, 0.2, 2.0);
  const Volume volume = Constant({ 20, 12, 30 }, 0.75f);
  // Along z through the middle: 30 index units; world length 30 (t = index).
  const apv::IndexRay ray{ { 10.3, 6.1, -5.0 }, { 0.0, 0.0, 1.0 } };
  const double tau = -std::log(1.0 - 0.2) / 2.0;
  const double expected = 1.0 - std::exp(-tau * 30.0);
  for (apv::SamplingMethod method : { apv::SamplingMethod::Adaptive, apv::SamplingMethod::Uniform })
  {
    const apv::RayResult r = Trace(volume, tf, method, 2.0, 8, ray, 100.0);
    EXPECT_NEAR(r.RGBA[3], expected, 1e-5);
    EXPECT_NEAR(r.RGBA[0], 0.8 * expected, 1e-5);
    EXPECT_NEAR(r.FirstHitDepth, 5.0, 1e-9);
    EXPECT_GT(r.Samples, 0u);
  }
}

// A constant volume: the data range, and so the transfer function's, is one
// value. Error-bounded merging must see a field that does not change (no
// 0 x inf = NaN that made every cell a sample): only ToleranceDepth cuts
// the ray.
TEST(RayCaster, AConstantVolumeIsFewSamplesUnderErrorBoundedMerging)
{
  const int n = 64;
  const apv::TransferFunctionTable tf(std::vector<std::array<double, 3>>(n, { 0.8, 0.6, 0.4 }),
    std::vector<double>(n, 0.2), 0.75, 0.75, 2.0);
  const Volume volume = Constant({ 20, 12, 30 }, 0.75f);
  const apv::IndexRay ray{ { 10.3, 6.1, -5.0 }, { 0.0, 0.0, 1.0 } };
  apv::AdaptiveTolerances tolerances{ 4.0, 8, 1.0 / 64 };
  tolerances.TransferFunction = &tf;
  tolerances.Criterion = apv::MergeCriterion::ErrorBound;
  tolerances.Error = 1e-4;
  const apv::RayResult r =
    Trace(volume, tf, apv::SamplingMethod::Adaptive, 2.0, 8, ray, 100.0, tolerances);
  const double tau = -std::log(1.0 - 0.2) / 2.0;
  EXPECT_NEAR(r.RGBA[3], 1.0 - std::exp(-tau * 30.0), 1e-5);
  // 30 units long, intervals of at most 4: 8 intervals, 9 samples.
  EXPECT_LE(r.Samples, 9u);
  EXPECT_GT(r.Samples, 1u);
}

TEST(RayCaster, TransparentPatchesAreNotSampled)
{
  const apv::TransferFunctionTable tf = StepTF(0.5, 0.2, 2.0);
  const Volume volume = Constant({ 16, 16, 16 }, 0.25f); // below the threshold
  const apv::IndexRay ray{ { 3.3, 4.1, -1.0 }, { 0.0, 0.0, 1.0 } };
  const apv::RayResult r = Trace(volume, tf, apv::SamplingMethod::Uniform, 0.99, 8, ray, 100.0);
  EXPECT_EQ(r.Samples, 0u);
  EXPECT_EQ(r.RGBA[3], 0.0f);
  EXPECT_TRUE(std::isinf(r.FirstHitDepth));
}

TEST(RayCaster, EarlyTerminationStopsSamplingFurtherPatches)
{
  const apv::TransferFunctionTable tf = StepTF(0.5, 1.0, 1.0);
  const Volume volume = Constant({ 8, 8, 64 }, 0.9f);
  const apv::IndexRay ray{ { 4.2, 4.4, -1.0 }, { 0.0, 0.0, 1.0 } };
  const apv::RayResult stopped =
    Trace(volume, tf, apv::SamplingMethod::Uniform, 0.99, 8, ray, 100.0);
  const apv::RayResult full = Trace(volume, tf, apv::SamplingMethod::Uniform, 2.0, 8, ray, 100.0);
  EXPECT_GE(stopped.RGBA[3], 0.99f);
  EXPECT_LT(stopped.Samples, full.Samples / 4);
  EXPECT_NEAR(full.RGBA[3], 1.0, 1e-6);
}

TEST(RayCaster, UniformSamplingSkipsTransparentPatchesWithoutChangingTheImage)
{
  // Blobs of matter in transparent air: 4-cell patches skip the air, one
  // patch over the whole volume skips nothing. A run opened or closed at a
  // skipped patch starts or ends at the multiple of the step inside it, as
  // without skipping, so both give the same image (to rounding: a sample
  // on a patch face may interpolate in the cell on either side).
  const apv::TransferFunctionTable tf = StepTF(0.5, 0.3, 2.0);
  Volume volume = Constant({ 24, 24, 24 }, 0.0f);
  for (int k = 0; k <= 24; ++k)
  {
    for (int j = 0; j <= 24; ++j)
    {
      for (int i = 0; i <= 24; ++i)
      {
        const double r1 = std::hypot(i - 6.0, j - 7.0, k - 5.0);
        const double r2 = std::hypot(i - 16.0, j - 15.0, k - 17.0);
        volume.Values[i + 25 * (j + 25 * k)] =
          static_cast<float>(std::max(std::max(0.0, 1.0 - r1 / 5.0), 1.0 - r2 / 6.5));
      }
    }
  }
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int differing = 0;
  for (int trial = 0; trial < 300; ++trial)
  {
    // Rays from below through both blobs' neighbourhood, tilted at random.
    const apv::IndexRay ray{ { 4.0 + 16.0 * u(rng), 4.0 + 16.0 * u(rng), -1.0 },
      { 0.3 * (u(rng) - 0.5), 0.3 * (u(rng) - 0.5), 1.0 } };
    const apv::RayResult skipped =
      Trace(volume, tf, apv::SamplingMethod::Uniform, 2.0, 4, ray, 100.0);
    const apv::RayResult whole =
      Trace(volume, tf, apv::SamplingMethod::Uniform, 2.0, 64, ray, 100.0);
    for (int c = 0; c < 4; ++c)
    {
      EXPECT_NEAR(skipped.RGBA[c], whole.RGBA[c], 1e-6) << "trial " << trial;
    }
    differing += skipped.RGBA[3] != whole.RGBA[3];
    EXPECT_LE(skipped.Samples, whole.Samples);
  }
  // Most rays agree to the bit; those that do not, by rounding.
  EXPECT_LT(differing, 30);
}

TEST(RayCaster, AStepTooFineForTheDepthsEndsAfterASkippedPatch)
{
  // Depths around 1e5 with a step of 1e-12: consecutive multiples cannot be
  // told apart (1e17 steps), so uniform sampling takes the entry and exit
  // only; opening a run after a skipped patch must not look for the
  // multiple before the entry there (that search would never end).
  const apv::TransferFunctionTable tf = StepTF(0.5, 0.3, 2.0);
  Volume volume = Constant({ 16, 16, 16 }, 0.1f);
  for (int k = 8; k <= 16; ++k)
  {
    for (int p = 0; p < 17 * 17; ++p)
    {
      volume.Values[p + 17 * 17 * k] = 0.9f;
    }
  }
  const apv::IndexRay ray{ { 5.3, 6.1, -1e5 }, { 0.0, 0.0, 1.0 } };
  const apv::RayResult r =
    Trace(volume, tf, apv::SamplingMethod::Uniform, 2.0, 4, ray, 2e5, { 4.0, 8, 1.0 / 64 }, 1e-12);
  EXPECT_GT(r.RGBA[3], 0.5f);
  EXPECT_LE(r.RGBA[3], 1.0f);
  EXPECT_LT(r.Samples, 10u);
}
