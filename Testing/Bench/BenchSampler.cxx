// SPDX-License-Identifier: BSD-3-Clause
// Throughput of the patch samplers (the renderer's hot path): samples/s and
// rays/s of the adaptive sampler at the default tolerances, and of the
// uniform baseline at 0.5 voxel, on the Marschner-Lobb field and on a smooth
// field, 64^3 points, one patch, an orthographic bundle of 256^2 rays.
// The counters are rates (benchmark::Counter::kIsRate), so the JSON output
// (--benchmark_out=file.json) carries samples/s and rays/s directly.
#include "PatchSampler.h"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

namespace
{

constexpr int kPoints = 64;
constexpr int kPixels = 256;

template <typename T>
struct Field
{
  std::vector<T> Values;
  double Range = 0.0;

  apv::PatchView<T> View() const
  {
    return apv::PatchView<T>{ this->Values.data(), { 1, kPoints, kPoints * kPoints },
      { kPoints - 1, kPoints - 1, kPoints - 1 } };
  }
};

// f(x, y, z) on [-1, 1]^3 sampled at kPoints^3 points, x fastest.
template <typename T, typename F>
Field<T> MakeField(F f)
{
  Field<T> r;
  r.Values.resize(static_cast<std::size_t>(kPoints) * kPoints * kPoints);
  const double h = 2.0 / (kPoints - 1);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  std::size_t n = 0;
  for (int k = 0; k < kPoints; ++k)
  {
    for (int j = 0; j < kPoints; ++j)
    {
      for (int i = 0; i < kPoints; ++i)
      {
        const T v = static_cast<T>(f(-1.0 + h * i, -1.0 + h * j, -1.0 + h * k));
        r.Values[n++] = v;
        lo = std::min(lo, static_cast<double>(v));
        hi = std::max(hi, static_cast<double>(v));
      }
    }
  }
  r.Range = hi - lo;
  return r;
}

double MarschnerLobb(double x, double y, double z)
{
  const double pi = std::acos(-1.0), fM = 6.0, alpha = 0.25;
  const double r = std::sqrt(x * x + y * y);
  const double rhoR = std::cos(2.0 * pi * fM * std::cos(pi * r / 2.0));
  return (1.0 - std::sin(pi * z / 2.0) + alpha * (1.0 + rhoR)) / (2.0 * (1.0 + alpha));
}

double Smooth(double x, double y, double z)
{
  return std::exp(-(x * x + 0.5 * y * y + 0.8 * z * z)) + 0.1 * x;
}

template <typename T>
const Field<T>& MarschnerLobbField()
{
  static const Field<T> f = MakeField<T>(MarschnerLobb);
  return f;
}

const Field<double>& SmoothField()
{
  static const Field<double> f = MakeField<double>(Smooth);
  return f;
}

// Parallel rays covering the bounding sphere of the patch, in index units
// (world unit = one voxel), along an oblique direction.
const std::vector<apv::IndexRay>& Rays()
{
  static const std::vector<apv::IndexRay> rays = []
  {
    const double d0[3] = { 0.6, 0.45, 0.66 };
    const double l = std::sqrt(d0[0] * d0[0] + d0[1] * d0[1] + d0[2] * d0[2]);
    const std::array<double, 3> d{ d0[0] / l, d0[1] / l, d0[2] / l };
    std::array<double, 3> e1{ d[1], -d[0], 0.0 };
    const double l1 = std::sqrt(e1[0] * e1[0] + e1[1] * e1[1]);
    e1 = { e1[0] / l1, e1[1] / l1, 0.0 };
    const std::array<double, 3> e2{ d[1] * e1[2] - d[2] * e1[1], d[2] * e1[0] - d[0] * e1[2],
      d[0] * e1[1] - d[1] * e1[0] };
    const double n = kPoints - 1, c = 0.5 * n, radius = 0.5 * std::sqrt(3.0) * n;
    std::vector<apv::IndexRay> r;
    for (int py = 0; py < kPixels; ++py)
    {
      for (int px = 0; px < kPixels; ++px)
      {
        const double a = radius * (2.0 * (px + 0.5) / kPixels - 1.0);
        const double b = radius * (2.0 * (py + 0.5) / kPixels - 1.0);
        apv::IndexRay ray;
        for (int k = 0; k < 3; ++k)
        {
          ray.origin[k] = c + a * e1[k] + b * e2[k] - 2.0 * radius * d[k];
        }
        ray.direction = d;
        r.push_back(ray);
      }
    }
    return r;
  }();
  return rays;
}

template <typename T, typename Sampler>
void Run(benchmark::State& state, const Field<T>& field, Sampler sample)
{
  const apv::PatchView<T> view = field.View();
  const std::vector<apv::IndexRay>& rays = Rays();
  apv::SampleList out;
  out.reserve(1024);
  double samples = 0.0, hits = 0.0;
  for (auto _ : state)
  {
    for (const apv::IndexRay& r : rays)
    {
      out.clear();
      sample(view, r, out);
      samples += static_cast<double>(out.size());
      hits += out.empty() ? 0.0 : 1.0;
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.counters["samples"] = benchmark::Counter(samples, benchmark::Counter::kIsRate);
  state.counters["rays"] = benchmark::Counter(hits, benchmark::Counter::kIsRate);
  state.counters["samples_per_ray"] = benchmark::Counter(hits > 0 ? samples / hits : 0.0);
}

template <typename T>
void Adaptive(benchmark::State& state, const Field<T>& field)
{
  // The default tolerances: 4 voxels, 8 intervals, 1/64 of the range.
  const apv::AdaptiveTolerances tol{ 4.0, 8, field.Range / 64.0 };
  Run(state, field,
    [&tol](const apv::PatchView<T>& v, const apv::IndexRay& r, apv::SampleList& out)
    { apv::SampleAdaptive(v, r, -HUGE_VAL, HUGE_VAL, tol, out); });
}

template <typename T>
void Uniform(benchmark::State& state, const Field<T>& field)
{
  Run(state, field,
    [](const apv::PatchView<T>& v, const apv::IndexRay& r, apv::SampleList& out)
    { apv::SampleUniform(v, r, -HUGE_VAL, HUGE_VAL, 0.5, out); });
}

void BM_SampleAdaptive_MarschnerLobb64(benchmark::State& state)
{
  Adaptive(state, MarschnerLobbField<double>());
}
void BM_SampleAdaptive_MarschnerLobb64Float(benchmark::State& state)
{
  Adaptive(state, MarschnerLobbField<float>());
}
void BM_SampleAdaptive_Smooth64(benchmark::State& state)
{
  Adaptive(state, SmoothField());
}
void BM_SampleUniform_MarschnerLobb64(benchmark::State& state)
{
  Uniform(state, MarschnerLobbField<double>());
}
void BM_SampleUniform_Smooth64(benchmark::State& state)
{
  Uniform(state, SmoothField());
}

BENCHMARK(BM_SampleAdaptive_MarschnerLobb64)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SampleAdaptive_MarschnerLobb64Float)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SampleAdaptive_Smooth64)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SampleUniform_MarschnerLobb64)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SampleUniform_Smooth64)->Unit(benchmark::kMillisecond);

} // namespace
