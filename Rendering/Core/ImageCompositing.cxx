// SPDX-License-Identifier: BSD-3-Clause
#include "ImageCompositing.h"

#include <algorithm>
#include <limits>

namespace apv
{

void CompositeInDepthOrder(const std::vector<FragmentView>& fragments, std::size_t count,
  float* outRGBA, float* outDepth, double terminationOpacity)
{
  const std::size_t k = fragments.size();
  std::vector<std::size_t> order(k);
  for (std::size_t p = 0; p < count; ++p)
  {
    std::size_t visible = 0;
    for (std::size_t f = 0; f < k; ++f)
    {
      if (fragments[f].RGBA[4 * p + 3] > 0.0f)
      {
        order[visible++] = f;
      }
    }
    std::stable_sort(order.begin(), order.begin() + visible,
      [&](std::size_t a, std::size_t b) { return fragments[a].Depth[p] < fragments[b].Depth[p]; });
    double c[4] = { 0.0, 0.0, 0.0, 0.0 };
    for (std::size_t v = 0; v < visible && c[3] < terminationOpacity; ++v)
    {
      const float* s = fragments[order[v]].RGBA + 4 * p;
      const double t = 1.0 - c[3];
      for (int ch = 0; ch < 4; ++ch)
      {
        c[ch] += t * s[ch];
      }
    }
    for (int ch = 0; ch < 4; ++ch)
    {
      outRGBA[4 * p + ch] = static_cast<float>(c[ch]);
    }
    outDepth[p] =
      visible > 0 ? fragments[order[0]].Depth[p] : std::numeric_limits<float>::infinity();
  }
}

} // namespace apv
