// SPDX-License-Identifier: BSD-3-Clause
// The load balancer's own cost: the entropies of about 10^5 patches (a
// 256^3 float volume cut into 5^3-cell patches, 132651 of them), and the
// assignment of 10^5 patch costs to 160 processes by each method. The paper
// calls this time negligible; these figures say how negligible.
#include "PatchAssignment.h"
#include "PatchEntropy.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

namespace
{
constexpr int N = 256;

const std::vector<float>& Volume()
{
  static const std::vector<float> values = []
  {
    std::vector<float> v(std::size_t(N) * N * N);
    std::size_t n = 0;
    for (int k = 0; k < N; ++k)
      for (int j = 0; j < N; ++j)
        for (int i = 0; i < N; ++i)
          v[n++] = float(std::sin(0.1 * i) * std::cos(0.07 * j) + 0.3 * std::sin(0.05 * k * i / N));
    return v;
  }();
  return values;
}

void BM_EntropyOf1e5Patches(benchmark::State& state)
{
  const std::vector<float>& v = Volume();
  const std::array<std::ptrdiff_t, 3> strides{ 1, N, std::ptrdiff_t(N) * N };
  const apv::PointExtent whole{ 0, N - 1, 0, N - 1, 0, N - 1 };
  const std::vector<apv::PointExtent> patches = apv::LatticePatches(whole, whole, { 5, 5, 5 });
  const apv::HistogramBins bins{ -1.3, 1.3, 256 };
  for (auto _ : state)
  {
    double sum = 0.0;
    for (const apv::PointExtent& e : patches)
    {
      const apv::PatchView<float> view{ v.data() + e[0] + e[2] * strides[1] + e[4] * strides[2],
        strides, { e[1] - e[0], e[3] - e[2], e[5] - e[4] } };
      sum += apv::SummarisePatch(view, bins).Entropy;
    }
    benchmark::DoNotOptimize(sum);
  }
  state.counters["patches"] = double(patches.size());
  state.counters["points"] = double(v.size());
}
BENCHMARK(BM_EntropyOf1e5Patches)->Unit(benchmark::kMillisecond);

void BM_Assign1e5Patches(benchmark::State& state)
{
  std::mt19937_64 random(7);
  std::lognormal_distribution<double> cost(0.0, 1.0);
  std::vector<double> costs(100000);
  for (double& c : costs)
    c = cost(random);
  const auto method = static_cast<apv::AssignmentMethod>(state.range(0));
  for (auto _ : state)
  {
    benchmark::DoNotOptimize(apv::AssignPatches(costs, 160, method));
  }
  state.SetLabel(apv::AssignmentMethodName(method));
}
BENCHMARK(BM_Assign1e5Patches)
  ->Arg(int(apv::AssignmentMethod::Paper))
  ->Arg(int(apv::AssignmentMethod::Contiguous))
  ->Arg(int(apv::AssignmentMethod::RoundRobin))
  ->Arg(int(apv::AssignmentMethod::LongestProcessingTime))
  ->Unit(benchmark::kMillisecond);
} // namespace
