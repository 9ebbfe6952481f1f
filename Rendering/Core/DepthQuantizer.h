// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file DepthQuantizer.h
 * @brief The paper's mixed logarithmic quantization of segment depth
 * (ALGORITHM.md section 3, Eq. 6 and Eq. 7), and an interpolating variant.
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_DepthQuantizer_h
#define apv_DepthQuantizer_h

#include "FastMath.h"

#include <cmath>
#include <vector>

namespace apv
{

/// How the preintegration table turns a segment's depth into table values.
enum class DepthQuantizerMode
{
  /// Eq. 6 picks one slice; the segment takes that slice's RGBA as it is.
  /// Every depth in a slice is treated as the slice depth D_r of Eq. 7, so
  /// the last slice overstates every D below its bound (2.25e-4 by default)
  /// and a ray cut into many tiny segments comes out too opaque.
  Paper,
  /// Opacity exact from the segment's mean extinction, colour = opacity x
  /// chroma, the chroma (premultiplied colour / opacity) interpolated
  /// between the two slices whose depths bracket D, linearly in log D and
  /// clamped at both ends. Splitting a constant segment then changes nothing
  /// but rounding.
  Improved
};

/// The parameters of Eq. 6 and Eq. 7. The defaults are the paper's.
struct DepthQuantizerParameters
{
  double U = 2.0;        ///< base of the coarse logarithmic range, > 1
  int S = 3;             ///< the coarse range is (U^-S, 1]; S >= 0
  double P = 10.0 / 9.0; ///< base of the fine logarithmic range, > 1
  int Q = 64;            ///< number of slices, >= S + 1

  bool operator==(const DepthQuantizerParameters& o) const
  {
    return this->U == o.U && this->S == o.S && this->P == o.P && this->Q == o.Q;
  }
  bool operator!=(const DepthQuantizerParameters& o) const { return !(*this == o); }
};

/**
 * @class DepthQuantizer
 * @brief Maps a normalised depth distance D (segment length / normalisation
 * length) to slices of the preintegration table.
 *
 * Slice r holds the depths in (B_(r+1), B_r], where the upper bounds are
 * B_r = U^-r for r <= S and B_r = U^-S P^(S-r) for S <= r <= Q-1, and
 * B_Q = 0 so that the last slice is [0, B_(Q-1)]. This is exactly Eq. 6: at a
 * boundary D = B_r the first and third cases give r (floor(-log D) of an
 * exact power), and D = B_(Q-1) is the second case. Floating point: the
 * bounds are the doubles std::pow(U, -r) and std::pow(U, -S) * std::pow(P, S - r),
 * and SliceIndex compares D against them exactly (the logarithm only gives a
 * first guess): D equal to the stored B_r always lands in slice r, the next
 * double above it in slice r - 1, whatever the rounding of the logarithm.
 * With U = 2 the bounds 1, 1/2, 1/4, 1/8 are exact; the fine bounds are the
 * rounded doubles (the stored B_4 is just below 0.1125, say).
 *
 * Depths above 1 (a segment longer than the normalisation length) go to
 * slice 0; D <= 0 and NaN go to slice Q-1.
 */
class DepthQuantizer
{
public:
  /// The paper's parameters, improved mode.
  DepthQuantizer()
    : DepthQuantizer(DepthQuantizerMode::Improved)
  {
  }

  /// Throws std::invalid_argument when U or P is not finite and > 1, S < 0,
  /// or Q < S + 1.
  explicit DepthQuantizer(DepthQuantizerMode mode, const DepthQuantizerParameters& params = {});

  DepthQuantizerMode GetMode() const { return this->Mode; }
  const DepthQuantizerParameters& GetParameters() const { return this->Params; }
  int GetNumberOfSlices() const { return this->Params.Q; }

  /// Eq. 6.
  int SliceIndex(double depth) const
  {
    if (!(depth > this->Upper[this->Params.Q - 1]))
    {
      return this->Params.Q - 1; // second case of Eq. 6, also D <= 0 and NaN
    }
    return this->SliceFromLog(depth, std::log(depth));
  }

  /// Eq. 7: the depth slice r is filled with (the midpoint of its range).
  double SliceDepth(int r) const { return this->Depth[r]; }

  /// B_r, the largest depth of slice r (B_Q = 0).
  double SliceUpperBound(int r) const { return this->Upper[r]; }

  /// Two slices and the weight of the second, for the improved mode:
  /// D_(Slice0) >= D >= D_(Slice1) with Slice1 = Slice0 + 1, and the weight
  /// linear in log D. Clamped: D >= D_0 gives (0, 0, 0) and D <= D_(Q-1)
  /// (also 0 and NaN) gives (Q-1, Q-1, 0).
  struct Blend
  {
    int Slice0;
    int Slice1;
    double Weight1;
  };
  Blend Interpolate(double depth) const { return this->InterpolateWith(depth, std::log(depth)); }

  /// Interpolate() with the inline logarithm (FastMath.h, 1e-12 absolute):
  /// the weight differs by that times 1 / log(D_r / D_(r+1)).
  Blend InterpolateFast(double depth) const
  {
    return this->InterpolateWith(depth, depth > 0.0 ? LogPositive(depth) : 0.0);
  }

  bool operator==(const DepthQuantizer& o) const
  {
    return this->Mode == o.Mode && this->Params == o.Params;
  }
  bool operator!=(const DepthQuantizer& o) const { return !(*this == o); }

private:
  // Interpolate() given log(depth) (read only when depth is inside the
  // slices' range).
  Blend InterpolateWith(double depth, double logDepth) const
  {
    const int last = this->Params.Q - 1;
    if (depth >= this->Depth[0])
    {
      return { 0, 0, 0.0 };
    }
    if (!(depth > this->Depth[last]))
    {
      return { last, last, 0.0 };
    }
    int r = this->SliceFromLog(depth, logDepth);
    // D_r is inside slice r, so D brackets with the neighbour on its side.
    if (depth > this->Depth[r])
    {
      --r;
    }
    return { r, r + 1, (this->LogDepth[r] - logDepth) * this->InvLogStep[r] };
  }

  // Eq. 6 for D > 0: a guess from the logarithm, then the exact comparison
  // with the stored bounds fixes its rounding at boundaries (and a guess off
  // by a slice or two elsewhere).
  int SliceFromLog(double depth, double logDepth) const
  {
    const int last = this->Params.Q - 1;
    double guess;
    if (depth > this->Upper[this->Params.S])
    {
      guess = -logDepth * this->InvLogU;
    }
    else
    {
      guess = this->Params.S - (logDepth + this->SLogU) * this->InvLogP;
    }
    int r = guess > 0.0 ? (guess < last ? static_cast<int>(guess) : last) : 0;
    while (r > 0 && depth > this->Upper[r])
    {
      --r;
    }
    while (r < last && depth <= this->Upper[r + 1])
    {
      ++r;
    }
    return r;
  }

  DepthQuantizerMode Mode;
  DepthQuantizerParameters Params;
  std::vector<double> Upper;      // B_0 .. B_Q
  std::vector<double> Depth;      // D_0 .. D_(Q-1)
  std::vector<double> LogDepth;   // log D_r
  std::vector<double> InvLogStep; // 1 / (log D_r - log D_(r+1))
  double InvLogU = 0.0;
  double InvLogP = 0.0;
  double SLogU = 0.0;
};

} // namespace apv

#endif
