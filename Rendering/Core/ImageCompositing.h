// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file ImageCompositing.h
 * @brief Sort-last compositing of whole images, one per process, in
 * visibility order: direct send. The image is cut into one strip per
 * process; every process sends each strip of its image to the strip's
 * owner, which composites the fragments of each pixel front to back by
 * their depth, and the strips are gathered on the root.
 *
 * Exact when each process's data is one convex region: along any ray the
 * regions' intervals are then disjoint, so ordering the fragments by depth
 * (any depth inside each interval: the first hit) is the visibility order.
 * (Compositing pairs of images in a tree, as z-buffer compositers do, is
 * not: a region between the two of a pair would land behind both.)
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_ImageCompositing_h
#define apv_ImageCompositing_h

#include <cstddef>
#include <vector>

namespace apv
{

/// Pixels [First, Last) of a strip.
struct PixelRange
{
  std::size_t First = 0;
  std::size_t Last = 0;
  std::size_t Size() const { return this->Last - this->First; }
};

/// Strip `rank` of `ranks` of an image of `pixels` pixels.
inline PixelRange StripOf(int rank, int ranks, std::size_t pixels)
{
  return { pixels * std::size_t(rank) / std::size_t(ranks),
    pixels * std::size_t(rank + 1) / std::size_t(ranks) };
}

/// One process's fragments of `count` pixels: premultiplied RGBA and the
/// depth used to order them (+inf, or any depth, where alpha is 0).
struct FragmentView
{
  const float* RGBA;
  const float* Depth;
};

/// Composites, per pixel, the fragments of every process front to back in
/// increasing depth (ties in the order given), into outRGBA (4 floats per
/// pixel) and outDepth (the nearest depth of a visible fragment, +inf where
/// none). Once the opacity reaches `terminationOpacity` the fragments
/// behind are left out, as early ray termination leaves them out of a
/// single-process render (a value above 1 keeps them all).
void CompositeInDepthOrder(const std::vector<FragmentView>& fragments, std::size_t count,
  float* outRGBA, float* outDepth, double terminationOpacity = 2.0);

} // namespace apv

#endif
