// SPDX-License-Identifier: BSD-3-Clause
// Fuzz target: the sampler's input ranges (issue 12, section 5). A small
// double volume whose values may be NaN, infinite, 1e30 or any double up
// to LargestScalarMagnitude; a
// spacing per axis from 2^-20 to 2^20 (about 1e-6 to 1e6); a ray that may
// run along faces, edges and vertices, start inside, or come from far
// away; and every tolerance, step and termination opacity, in range and
// out of it. The ray goes through the core's whole path (RayCaster: the
// patch walk, the sampler, the compositor) and through the one-patch
// samplers, and the properties the headers promise are checked:
// - depths are finite and strictly increasing within a package, and do
//   not go back between packages; they lie within [tMin, tMax];
// - a value is finite, or NaN (the marker of a gap), never infinite;
// - a one-patch list starts at the patch entry and ends at its exit;
// - the pixel is finite, its opacity in [0, 1], its premultiplied colour
//   at most its opacity (every colour of the table is in [0, 1]).
// A hang or a crash is a bug as much as a failed check.
#include "FuzzBytes.h"

#include "Compositor.h"
#include "PatchGrid.h"
#include "PatchSampler.h"
#include "PreintegrationTable.h"
#include "RayCaster.h"
#include "TransferFunctionTable.h"

#include <array>
#include <cmath>
#include <vector>

namespace
{
using apvFuzz::FuzzBytes;

// One transfer function for every input (the table takes a while to
// build): transparent below 0.2, a ramp, a step to full opacity at 0.7 and
// a transparent band above 0.9, so that runs, skipped patches, merged
// transparent intervals and early termination all occur.
const apv::TransferFunctionTable& TransferFunction()
{
  static const apv::TransferFunctionTable tf = []
  {
    const int n = 64;
    std::vector<std::array<double, 3>> colours(n);
    std::vector<double> opacities(n);
    for (int k = 0; k < n; ++k)
    {
      const double x = k / double(n - 1);
      colours[k] = { x, 1.0 - x, 0.5 };
      opacities[k] = x < 0.2 ? 0.0 : x < 0.7 ? (x - 0.2) : x < 0.9 ? 1.0 : 0.0;
    }
    return apv::TransferFunctionTable(colours, opacities, 0.0, 1.0, 1.0);
  }();
  return tf;
}

const apv::PreintegrationTable& Table()
{
  static const apv::PreintegrationTable table = []
  {
    apv::PreintegrationSettings settings;
    settings.NormalisationLength = 8.0;
    apv::PreintegrationTable t;
    t.Build(TransferFunction(), settings, 1);
    return t;
  }();
  return table;
}

double DataValue(FuzzBytes& in)
{
  const std::uint8_t code = in.Byte();
  if (code < 224)
  {
    return code / 223.0; // the transfer function's range
  }
  switch (code % 8)
  {
    case 0:
      return std::nan("");
    case 1:
      return HUGE_VAL;
    case 2:
      return -HUGE_VAL;
    case 3:
      return 1e30;
    case 4:
      return -1e30;
    case 5:
      return 0.5 + 1e-30 * in.Int(-128, 127); // a value range of 1e-30
    default:
    {
      // Any double the samplers take (Sample.h): finite values beyond
      // LargestScalarMagnitude are refused by the mapper, so here they
      // stand at the limit.
      const double v = in.RawDouble();
      return std::fabs(v) > apv::LargestScalarMagnitude && std::isfinite(v)
        ? std::copysign(apv::LargestScalarMagnitude, v)
        : v;
    }
  }
}

// Checks one ray's packages as SampleRay emits them.
struct PackageCheck
{
  double TMin, TMax;
  double LastDepth = -HUGE_VAL;

  void operator()(const apv::Sample* samples, std::size_t count)
  {
    for (std::size_t i = 0; i < count; ++i)
    {
      const double t = samples[i].depth;
      APV_FUZZ_CHECK(std::isfinite(t), "a sample depth is finite");
      if (std::isinf(samples[i].value) && std::getenv("APV_FUZZ_VERBOSE"))
      {
        std::fprintf(stderr, "infinite value at depth %.17g, sample %zu of %zu\n", t, i, count);
      }
      APV_FUZZ_CHECK(!std::isinf(samples[i].value), "a sample value is finite or NaN");
      APV_FUZZ_CHECK(i == 0 ? t >= this->LastDepth : t > samples[i - 1].depth,
        "depths increase (strictly within a package)");
      APV_FUZZ_CHECK(t >= this->TMin && t <= this->TMax, "a sample lies within [tMin, tMax]");
    }
    if (count > 0)
    {
      this->LastDepth = samples[count - 1].depth;
    }
  }
};

void CheckPatchList(const apv::SampleList& list, double tMin, double tMax, const apv::IndexRay& ray,
  const std::array<int, 3>& cells)
{
  if (std::getenv("APV_FUZZ_VERBOSE"))
  {
    std::fprintf(stderr,
      "cells %d %d %d, origin %.17g %.17g %.17g, direction %.17g %.17g %.17g, t [%.17g, %.17g]\n",
      cells[0], cells[1], cells[2], ray.origin[0], ray.origin[1], ray.origin[2], ray.direction[0],
      ray.direction[1], ray.direction[2], tMin, tMax);
    for (const apv::Sample& s : list)
    {
      std::fprintf(stderr, "  sample %.17g %.17g\n", s.depth, s.value);
    }
  }
  for (std::size_t i = 0; i < list.size(); ++i)
  {
    APV_FUZZ_CHECK(std::isfinite(list[i].depth), "a one-patch depth is finite");
    APV_FUZZ_CHECK(!std::isinf(list[i].value), "a one-patch value is finite or NaN");
    APV_FUZZ_CHECK(i == 0 || list[i].depth > list[i - 1].depth, "one-patch depths increase");
    APV_FUZZ_CHECK(list[i].depth >= tMin && list[i].depth <= tMax, "a one-patch sample in range");
  }
  // A ray only through empty cells gives just the NaN marker
  // (PatchSampler.h); any other list has its entry and its exit.
  APV_FUZZ_CHECK(list.size() != 1 || std::isnan(list[0].value),
    "a one-patch list has its entry and its exit, or is the lone gap marker");
}
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  FuzzBytes in(data, size);
  std::array<int, 3> cells;
  std::array<double, 3> spacing;
  for (int a = 0; a < 3; ++a)
  {
    cells[a] = in.Int(1, 6);
    spacing[a] = in.Scale(-20, 20);
  }
  const int patchSize = in.Int(1, 4);
  std::vector<double> values(std::size_t(cells[0] + 1) * (cells[1] + 1) * (cells[2] + 1));
  for (double& v : values)
  {
    v = DataValue(in);
  }
  if (std::getenv("APV_FUZZ_VERBOSE"))
  {
    for (double v : values)
    {
      std::fprintf(stderr, "%.17g ", v);
    }
    std::fprintf(stderr, "\n");
  }
  const apv::PatchView<double> volume{ values.data(),
    { 1, cells[0] + 1, std::ptrdiff_t(cells[0] + 1) * (cells[1] + 1) }, cells };

  // The ray, as the mapper makes it: a world direction (axis-parallel,
  // diagonal or in between; eighths, so that faces, edges and vertices are
  // hit exactly) over the spacing gives the index direction per world unit.
  apv::IndexRay ray;
  double minSpacing = HUGE_VAL, maxSpacing = 0.0;
  for (int a = 0; a < 3; ++a)
  {
    const int kind = in.Int(0, 15);
    ray.origin[a] = kind == 0 ? in.RawDouble()
      : kind == 1             ? 1e8 * in.Int(-2, 2)
                              : in.Int(-4 * cells[a], 8 * cells[a]) / 4.0;
    ray.direction[a] = in.Int(-8, 8) / 8.0 / spacing[a];
    minSpacing = std::min(minSpacing, spacing[a]);
    maxSpacing = std::max(maxSpacing, spacing[a]);
  }
  double diagonal = 0.0;
  for (int a = 0; a < 3; ++a)
  {
    diagonal += (cells[a] * spacing[a]) * (cells[a] * spacing[a]);
  }
  const double tMin = in.Byte() % 4 == 0 ? in.Edgy(0.0, 1.0) * std::sqrt(diagonal) : 0.0;
  const double tMax = in.Byte() % 4 == 0 ? in.Edgy(0.0, 4.0) * std::sqrt(diagonal) : HUGE_VAL;

  apv::RaySettings settings;
  settings.Sampling = in.Byte() % 2 ? apv::SamplingMethod::Uniform : apv::SamplingMethod::Adaptive;
  // A uniform step below maxSpacing / 256 is a legitimate frame of
  // billions of samples across the long cells of a 1e-6 : 1e6 grid, not a
  // bug; out-of-range steps (0, negative, NaN, inf) are fuzzed as they are.
  const double stepVoxels = in.Edgy(1.0 / 64.0, 8.0);
  settings.Step = std::isfinite(stepVoxels) && stepVoxels > 0.0
    ? std::max(stepVoxels * minSpacing, maxSpacing / 256.0)
    : stepVoxels;
  settings.Tolerances.Criterion =
    in.Byte() % 2 ? apv::MergeCriterion::ErrorBound : apv::MergeCriterion::PaperTolerances;
  settings.Tolerances.Depth = in.Edgy(0.0, 16.0) * minSpacing;
  settings.Tolerances.Number = in.Int(-2, 40);
  settings.Tolerances.Range = in.Edgy(0.0, 1.0);
  settings.Tolerances.Error = in.Edgy(0.0, 0.1) / minSpacing;
  const bool withTransferFunction =
    settings.Tolerances.Criterion == apv::MergeCriterion::ErrorBound || in.Byte() % 2;
  settings.Tolerances.TransferFunction = withTransferFunction ? &TransferFunction() : nullptr;

  apv::PatchGrid patches(cells, patchSize);
  patches.ComputeStatistics(volume);
  patches.ComputeVisibility(
    [](double lo, double hi) { return TransferFunction().RangeHasOpacity(lo, hi); });
  apv::CompositorSettings compositing;
  compositing.TerminationOpacity = in.Byte() % 2 ? 1.0 : in.Fraction(0.5, 1.0);
  if (settings.Sampling == apv::SamplingMethod::Uniform)
  {
    compositing.FixedLength = settings.Step;
  }
  const apv::Compositor compositor(Table(), compositing);
  const apv::VolumeScene<double> scene{ volume, &patches, &compositor, settings };
  apv::RayCaster<double> caster(scene);

  PackageCheck check{ std::isnan(tMin) ? -HUGE_VAL : tMin, std::isnan(tMax) ? HUGE_VAL : tMax };
  caster.SampleRay(ray, tMin, tMax,
    [&](const apv::Sample* samples, std::size_t count, bool)
    {
      check(samples, count);
      return false;
    });

  const apv::RayResult pixel = caster.Trace(ray, tMin, tMax);
  for (float channel : pixel.RGBA)
  {
    APV_FUZZ_CHECK(std::isfinite(channel), "the pixel is finite");
  }
  const float alpha = pixel.RGBA[3];
  APV_FUZZ_CHECK(alpha >= 0.0f && alpha <= 1.0f + 1e-6f, "the opacity is in [0, 1]");
  for (int c = 0; c < 3; ++c)
  {
    APV_FUZZ_CHECK(pixel.RGBA[c] >= 0.0f && pixel.RGBA[c] <= alpha + 1e-5f,
      "a premultiplied colour is at most the opacity");
  }

  // The whole volume as one patch, through the one-patch samplers.
  apv::SampleList list;
  const double lo = std::isnan(tMin) ? -HUGE_VAL : tMin, hi = std::isnan(tMax) ? HUGE_VAL : tMax;
  if (settings.Sampling == apv::SamplingMethod::Uniform)
  {
    apv::SampleUniform(volume, ray, tMin, tMax, settings.Step, list);
  }
  else
  {
    apv::SampleAdaptive(volume, ray, tMin, tMax, settings.Tolerances, list);
  }
  if (std::getenv("APV_FUZZ_VERBOSE"))
  {
    std::fprintf(stderr,
      "%s, %s, step %.17g, depth %.17g, number %d, range %.17g, error %.17g, tf %d\n",
      settings.Sampling == apv::SamplingMethod::Uniform ? "uniform" : "adaptive",
      settings.Tolerances.Criterion == apv::MergeCriterion::ErrorBound ? "error bound" : "paper",
      settings.Step, settings.Tolerances.Depth, settings.Tolerances.Number,
      settings.Tolerances.Range, settings.Tolerances.Error, withTransferFunction ? 1 : 0);
  }
  CheckPatchList(list, lo, hi, ray, cells);
  return 0;
}
