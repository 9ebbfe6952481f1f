// SPDX-License-Identifier: BSD-3-Clause
// Cost of the preintegration table build (64 x 256 x 256, both modes, one
// thread and all threads) and compositing throughput (segments/s) through
// the table and by post-classification. The counters are rates
// (benchmark::Counter::kIsRate), so the JSON output (--benchmark_out=file.json)
// carries entries/s and segments/s directly.
#include "Compositor.h"
#include "PreintegrationTable.h"

#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

namespace
{

constexpr int kEntries = 256;

// A transfer function like the presets people use: transparent low range, a
// soft ramp, a narrow bright peak; or, as a worst case for the accurate
// mode's branches, independent random entries with step edges.
apv::TransferFunctionTable MakeTransferFunction(bool irregular)
{
  std::vector<std::array<double, 3>> colors(kEntries);
  std::vector<double> opacities(kEntries);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int k = 0; k < kEntries; ++k)
  {
    const double x = k / (kEntries - 1.0);
    if (irregular)
    {
      colors[k] = { u(rng), u(rng), u(rng) };
      const double pick = u(rng);
      opacities[k] = pick < 0.25 ? 0.0 : (pick < 0.35 ? 1.0 : u(rng) * u(rng));
    }
    else
    {
      colors[k] = { x, 0.5 + 0.5 * std::sin(4.0 * x), 1.0 - x };
      opacities[k] = x < 0.3
        ? 0.0
        : (x < 0.5 ? 0.5 * (x - 0.3) : 0.1 + 0.8 * std::exp(-std::pow((x - 0.8) / 0.05, 2.0)));
    }
  }
  return apv::TransferFunctionTable(colors, opacities, 0.0, 1.0, 1.0);
}

apv::PreintegrationSettings MakeSettings(
  apv::PreintegrationMode integration, apv::DepthQuantizerMode depth, bool fractional)
{
  apv::PreintegrationSettings s;
  s.Integration = integration;
  s.Quantizer = apv::DepthQuantizer(depth);
  s.FractionalIndex = fractional;
  s.NormalisationLength = 443.0; // the diagonal of a 256^3 volume, unit spacing
  return s;
}

// Args: accurate (0 = paper Eq. 5), threads (0 = all), irregular TF,
// baseline (1 = the portable build kernel even where the CPU has x86-64-v3).
// The label names the kernel that ran. The table is in the mapper's default
// layout: improved depth mode, chroma table only.
void BM_PreintegrationTableBuild(benchmark::State& state)
{
  const auto mode =
    state.range(0) ? apv::PreintegrationMode::Accurate : apv::PreintegrationMode::PaperEq5;
  const int threads = static_cast<int>(state.range(1));
  const apv::TransferFunctionTable tf = MakeTransferFunction(state.range(2) != 0);
  const apv::PreintegrationSettings settings =
    MakeSettings(mode, apv::DepthQuantizerMode::Improved, false);
  apv::PreintegrationTable table;
  if (state.range(3))
  {
    table.SetKernel(apv::PreintegrationTable::Kernel::Baseline);
  }
  table.Build(tf, settings, threads); // first touch of the 64 MiB outside the timing
  for (auto _ : state)
  {
    table.Build(tf, settings, threads);
    benchmark::DoNotOptimize(table.Lookup(0.5, 0.6, 1.0));
    benchmark::ClobberMemory();
  }
  state.SetLabel(table.GetLastKernel());
  state.counters["entries/s"] =
    benchmark::Counter(static_cast<double>(table.GetNumberOfSlices()) * kEntries * kEntries,
      benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_PreintegrationTableBuild)
  ->ArgNames({ "accurate", "threads", "irregular", "baseline" })
  ->ArgsProduct({ { 0, 1 }, { 1, 0 }, { 0, 1 }, { 0, 1 } })
  ->Unit(benchmark::kMillisecond)
  ->UseRealTime();

// Rays of adaptive samples: log-uniform segment lengths (1e-3 to 3 world
// units), values a random walk over the range, as one package per ray.
std::vector<apv::SampleList> MakeRays(int rays, int samplesPerRay)
{
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<apv::SampleList> out(rays);
  for (apv::SampleList& ray : out)
  {
    double depth = 10.0 * u(rng);
    double value = u(rng);
    for (int k = 0; k < samplesPerRay; ++k)
    {
      ray.push_back({ depth, value });
      depth += std::pow(10.0, -3.0 + 3.5 * u(rng));
      value = std::fabs(value + 0.1 * (u(rng) - 0.5));
      value = value > 1.0 ? 2.0 - value : value;
    }
  }
  return out;
}

// Args: 0 improved, 1 improved with fractional lookup, 2 paper (Eq. 5 and
// Eq. 6 lookup), 3 post-classification. Early termination off, so every
// segment is composited.
void BM_CompositeSegments(benchmark::State& state)
{
  const int method = static_cast<int>(state.range(0));
  const apv::TransferFunctionTable tf = MakeTransferFunction(false);
  apv::PreintegrationTable table;
  std::unique_ptr<apv::Compositor> compositor;
  apv::CompositorSettings cs;
  cs.TerminationOpacity = 2.0;
  if (method == 3)
  {
    compositor = std::make_unique<apv::Compositor>(tf, cs);
  }
  else
  {
    table.Build(tf,
      method == 2
        ? MakeSettings(apv::PreintegrationMode::PaperEq5, apv::DepthQuantizerMode::Paper, false)
        : MakeSettings(
            apv::PreintegrationMode::Accurate, apv::DepthQuantizerMode::Improved, method == 1),
      0);
    compositor = std::make_unique<apv::Compositor>(table, cs);
  }
  const int samplesPerRay = 64;
  const std::vector<apv::SampleList> rays = MakeRays(4096, samplesPerRay);
  double sum = 0.0;
  for (auto _ : state)
  {
    for (const apv::SampleList& ray : rays)
    {
      apv::RayAccumulator acc;
      compositor->Composite(ray, acc);
      sum += acc.RGBA[3];
    }
  }
  benchmark::DoNotOptimize(sum);
  const double segments = static_cast<double>(rays.size()) * (samplesPerRay - 1);
  state.counters["segments/s"] = benchmark::Counter(
    segments * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  static const char* names[] = { "improved", "improved-fractional", "paper",
    "post-classification" };
  state.SetLabel(names[method]);
}
BENCHMARK(BM_CompositeSegments)->ArgName("method")->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

} // namespace
