// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file PatchSampler.h
 * @brief The samplers of one ray through one patch: the paper's adaptive
 * sampling (ALGORITHM.md section 2) and its uniform baseline. Both produce an
 * apv::SampleList (the paper's OSPP).
 *
 * The ray is clipped to the patch box [0, cells]^3 (index space) and to
 * [tMin, tMax], then its cells are visited in order by a 3D DDA
 * (Amanatides-Woo). Each visited cell yields one piece [ta, tb] of the ray;
 * pieces of zero length (a ray through an edge or a vertex, or rounding) are
 * skipped, which keeps depths strictly increasing.
 *
 * Non-finite data: a cell with a NaN or infinite vertex is empty. A run of
 * empty pieces produces, in order, the last valid point before it, one
 * sample with value NaN in the middle of the run, and the first valid point
 * after it (a run at the patch entry or exit lacks the corresponding valid
 * point; a ray only through empty cells gives just the NaN marker).
 *
 * The per-ray work allocates nothing but the growth of the caller's vector
 * (samples are collected in a small buffer on the stack and appended in
 * blocks).
 *
 * This header belongs to the VTK-free core: plain C++ only.
 */
#ifndef apv_PatchSampler_h
#define apv_PatchSampler_h

#include "ExtremalPoints.h"
#include "RayCellCubic.h"
#include "Sample.h"
#include "TransferFunctionTable.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <type_traits>

namespace apv
{

/// Tolerances of the adaptive sampler's merging of monotone intervals.
struct AdaptiveTolerances
{
  /// Maximum length of a merged interval, in world units (the ray
  /// parameter t).
  double depth;
  /// Maximum number of cell monotone intervals merged into one.
  int num;
  /// Maximum |s(end) - s(start)| of a merged interval, in scalar units.
  double range;
  /// Optional: the transfer function, so that its fully transparent scalar
  /// ranges get no samples they do not need. While all the values of a
  /// merged interval stay in such a range (RangeHasOpacity false), tol.num,
  /// tol.range and monotonicity do not apply and extremal points are not
  /// kept: the interval composites to nothing whatever the field does inside
  /// it, and so does the linear ramp between its ends. A monotone cell piece
  /// whose values are all transparent is not subdivided. Pieces that reach
  /// an opaque value are sampled exactly as without it; tol.depth still
  /// bounds every interval. Null: the paper's merging.
  const TransferFunctionTable* transparency = nullptr;
};

/// Appends to `out` the adaptive sampling points of `ray` inside `patch`,
/// restricted to t in [tMin, tMax]: the patch entry and exit, the extremal
/// points of the trilinear interpolant, and the ends of the merged monotone
/// intervals (ALGORITHM.md section 2). Appends nothing if the ray misses.
template <typename T>
void SampleAdaptive(const PatchView<T>& patch, const IndexRay& ray, double tMin, double tMax,
  const AdaptiveTolerances& tol, SampleList& out);

/// Appends to `out` the uniform sampling points of `ray` inside `patch`
/// restricted to [tMin, tMax]: the patch entry, every t = k * step (k an
/// integer; computed as double(k) * step, so adjacent patches produce the
/// same depths) strictly between entry and exit, and the exit. Appends
/// nothing if the ray misses. A step that is not positive and finite, or so
/// small that k * step cannot resolve consecutive multiples at these depths
/// (|t| / step >= 2^52), gives entry and exit only.
template <typename T>
void SampleUniform(const PatchView<T>& patch, const IndexRay& ray, double tMin, double tMax,
  double step, SampleList& out);

namespace detail
{

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Relative rounding noise of a cell's cubic: differences of values of the
/// cubic, or coefficient sums, at most this times the cell's value range
/// (max - min of s_ijk) are indistinguishable from zero (c1..c3 carry errors
/// of a few eps times that range, see RayCellCubicU()). Such an interval
/// counts as constant, and such a cell is not searched for extremal points:
/// they would be rounding artefacts, e.g. on a linear ramp seen
/// perpendicular to its gradient.
constexpr double kFlatNoise = 64.0 * std::numeric_limits<double>::epsilon();

/// The most pieces one monotone piece of a cell is cut into by value
/// (see AdaptiveBuilder::Subdivide): bounds the samples per cell when
/// tol.range is tiny against the cell's value change.
constexpr double kMaxSubdivision = 64.0;

/// How far from its target value a cut point of Subdivide may land, as a
/// fraction of the value step between cuts.
constexpr double kCutTolerance = 1e-3;

/// A ray clipped to a patch.
struct ClippedRay
{
  double tEnter;
  double tExit;
  Point3 origin;
  /// The direction, with components whose inverse is not finite set to 0
  /// (subnormal components: the ray moves by less than 1e-300 index units
  /// per world unit along them).
  Point3 dir;
  /// 1 / dir, or 0 where dir is 0.
  Point3 inv;
};

/// Clips the ray to the box [0, cells]^3 and to [tMin, tMax]. Returns false
/// (the ray misses) also for an empty patch, a zero direction, a
/// zero-length overlap (e.g. touching only a corner) and any NaN input.
inline bool ClipRay(
  const std::array<int, 3>& cells, const IndexRay& ray, double tMin, double tMax, ClippedRay& c)
{
  if (!(tMin <= tMax))
  {
    return false;
  }
  double t0 = tMin;
  double t1 = tMax;
  bool moving = false;
  for (int a = 0; a < 3; ++a)
  {
    const double o = ray.origin[a];
    const double d = ray.direction[a];
    if (cells[a] <= 0 || !std::isfinite(o) || !std::isfinite(d))
    {
      return false;
    }
    c.origin[a] = o;
    const double inv = 1.0 / d;
    if (d != 0.0 && std::isfinite(inv))
    {
      moving = true;
      c.dir[a] = d;
      c.inv[a] = inv;
      // Same expression as the DDA's crossings, (boundary - o) * inv, so the
      // clipped exit and the last crossing agree bit for bit.
      double ta = (0.0 - o) * inv;
      double tb = (static_cast<double>(cells[a]) - o) * inv;
      if (tb < ta)
      {
        std::swap(ta, tb);
      }
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    else
    {
      c.dir[a] = 0.0;
      c.inv[a] = 0.0;
      if (!(o >= 0.0 && o <= static_cast<double>(cells[a])))
      {
        return false;
      }
    }
  }
  if (!moving || !(t0 < t1))
  {
    return false;
  }
  c.tEnter = t0;
  c.tExit = t1;
  return true;
}

/// Collects a ray's samples on the stack and hands them to the caller's
/// vector in blocks. Appending is then a store and an increment, with no
/// capacity check per sample, and both the drop of a sample (a pending
/// interval end that gets merged) and the strictly-increasing guard are
/// branch-free: whether a merge happens depends on the data, so a branch
/// there is mispredicted about as often as not.
class SampleWriter
{
public:
  explicit SampleWriter(SampleList& out)
    : Out(out)
  {
  }

  /// Appends (t, v) if `keep` and t is beyond the last appended depth (a
  /// last guard against rounding ties; earlier content of the caller's
  /// vector is not compared with).
  void Put(double t, double v, bool keep = true)
  {
    this->Buf[this->N] = Sample{ t, v };
    const bool ok = keep & (t > this->Last);
    this->N += ok;
    this->Last = ok ? t : this->Last;
    if (this->N == kCapacity)
    {
      this->Flush();
    }
  }

  /// Appends the gap marker of an empty run [ta, tb]: a NaN at its middle.
  /// A run too short for a representable midpoint is not marked: it has no
  /// visible extent.
  void PutGap(double ta, double tb)
  {
    const double mid = ta + 0.5 * (tb - ta);
    this->Put(mid, std::numeric_limits<double>::quiet_NaN(), mid > ta && mid < tb);
  }

  void Flush()
  {
    this->Out.insert(this->Out.end(), this->Buf, this->Buf + this->N);
    this->N = 0;
  }

private:
  static constexpr int kCapacity = 64;
  SampleList& Out;
  Sample Buf[kCapacity];
  int N = 0;
  double Last = -kInf;
};

template <typename T>
inline bool AllFinite(const CellValues& v)
{
  if constexpr (std::is_floating_point_v<T>)
  {
    // x - x is 0 for finite x and NaN for NaN and infinities; written
    // without short-circuit so that it compiles to a few packed operations.
    bool ok = true;
    for (double x : v)
    {
      ok &= (x - x == 0.0);
    }
    return ok;
  }
  else
  {
    (void)v;
    return true;
  }
}

/// The 3D DDA over the cells of a clipped ray. Calls
/// visit(ta, tb, values, valid, p0, dp) for every piece of positive length,
/// in order: values are the cell's vertex values, valid says they are all
/// finite, p0 is the piece's start in the cell's local coordinates and dp
/// its displacement (so the piece is p0 + u dp, u in [0, 1]). The pieces
/// tile [tEnter, tExit] exactly: each starts where the previous one ended,
/// the last ends at tExit.
template <typename T, typename Visitor>
inline void WalkCells(const PatchView<T>& patch, const ClippedRay& r, Visitor& visit)
{
  const std::array<std::ptrdiff_t, 3>& st = patch.strides;
  const std::array<int, 3>& cells = patch.cells;
  std::ptrdiff_t off[8];
  for (int c = 0; c < 8; ++c)
  {
    off[c] = ((c & 1) ? st[0] : 0) + ((c & 2) ? st[1] : 0) + ((c & 4) ? st[2] : 0);
  }

  int cell[3];
  int step[3];
  int lastCell[3]; // no crossing out of this cell along the axis (tExit ends it)
  double oc[3];    // origin relative to the current cell's corner
  double bound[3]; // the index coordinate of the next face crossed along the axis
  for (int a = 0; a < 3; ++a)
  {
    const double p = r.origin[a] + r.tEnter * r.dir[a];
    // On a boundary, take the cell the ray goes into; clamping absorbs
    // entry points that rounding put just outside the box.
    double c = r.dir[a] < 0.0 ? std::ceil(p) - 1.0 : std::floor(p);
    c = std::min(std::max(c, 0.0), static_cast<double>(cells[a] - 1));
    cell[a] = static_cast<int>(c);
    step[a] = (r.dir[a] > 0.0) - (r.dir[a] < 0.0);
    lastCell[a] = step[a] > 0 ? cells[a] - 1 : step[a] < 0 ? 0 : cell[a];
    oc[a] = r.origin[a] - c;
    bound[a] = step[a] > 0 ? c + 1.0 : c;
  }
  // The t at which the ray leaves the current cell across axis a, computed
  // from the face's coordinate each time (no accumulated tDelta, so no
  // drift; the same expression as in ClipRay); infinite on the patch's last
  // cell along the axis, whose exit is tExit.
  auto crossing = [&](int a) -> double
  { return cell[a] != lastCell[a] ? (bound[a] - r.origin[a]) * r.inv[a] : kInf; };
  double tNext[3] = { crossing(0), crossing(1), crossing(2) };

  const T* base = patch.values + cell[0] * st[0] + cell[1] * st[1] + cell[2] * st[2];
  CellValues v;
  for (int c = 0; c < 8; ++c)
  {
    v[c] = static_cast<double>(base[off[c]]);
  }
  bool valid = AllFinite<T>(v);

  // The four vertices with bit `a` clear, per axis: after a single step along
  // a, the vertices of the face shared with the previous cell are moved
  // instead of being loaded and converted again.
  static constexpr int kLow[3][4] = { { 0, 2, 4, 6 }, { 0, 1, 4, 5 }, { 0, 1, 2, 3 } };

  double tCur = r.tEnter;
  for (;;)
  {
    const double tAxis = std::min(tNext[0], std::min(tNext[1], tNext[2]));
    const bool last = !(tAxis < r.tExit);
    const double tEnd = last ? r.tExit : tAxis;
    if (tEnd > tCur)
    {
      const double len = tEnd - tCur;
      Point3 p0;
      Point3 dp;
      for (int a = 0; a < 3; ++a)
      {
        p0[a] = oc[a] + tCur * r.dir[a];
        dp[a] = len * r.dir[a];
      }
      visit(tCur, tEnd, v, valid, p0, dp);
      tCur = tEnd;
    }
    if (last)
    {
      break;
    }
    // Step every axis crossed at tAxis at once: a ray through an edge or a
    // vertex goes straight to the diagonal neighbour.
    int stepped = 0;
    int axis = 0;
    for (int a = 0; a < 3; ++a)
    {
      if (tNext[a] <= tAxis)
      {
        cell[a] += step[a];
        oc[a] -= step[a];
        bound[a] += step[a];
        base += step[a] * st[a];
        tNext[a] = crossing(a);
        ++stepped;
        axis = a;
      }
    }
    if (stepped == 1)
    {
      const int m = 1 << axis;
      const int* low = kLow[axis];
      if (step[axis] > 0)
      {
        for (int q = 0; q < 4; ++q)
        {
          v[low[q]] = v[low[q] | m];
          v[low[q] | m] = static_cast<double>(base[off[low[q] | m]]);
        }
      }
      else
      {
        for (int q = 0; q < 4; ++q)
        {
          v[low[q] | m] = v[low[q]];
          v[low[q]] = static_cast<double>(base[off[low[q]]]);
        }
      }
    }
    else
    {
      for (int c = 0; c < 8; ++c)
      {
        v[c] = static_cast<double>(base[off[c]]);
      }
    }
    valid = AllFinite<T>(v);
  }
}

/// +1, -1 or 0 (constant within the cell's rounding noise).
inline int Monotonicity(double delta, double noise)
{
  return (delta > noise) - (delta < -noise);
}

/// Where a builder is along the ray: before the first valid piece, in a run
/// of valid pieces, or in a run of empty (non-finite) cells.
enum RunState
{
  None,
  Valid,
  Gap
};

/// The adaptive sampler's per-cell work and the streaming merge of monotone
/// intervals along the ray.
///
/// Merge state: S is the last emitted sample (the start of the merged
/// interval being built), P its current end (pending: it is removed if the
/// next interval can be merged), N the number of cell intervals merged into
/// [S, P], D their common monotonicity (0 while all are constant). P is
/// forced (never removed) when it is an extremal point.
class AdaptiveBuilder
{
public:
  AdaptiveBuilder(SampleList& out, const AdaptiveTolerances& tol)
    : W(out)
    , Tol(tol)
  {
  }

  void operator()(
    double ta, double tb, const CellValues& v, bool valid, const Point3& p0, const Point3& dp)
  {
    if (!valid)
    {
      if (this->State == Valid)
      {
        this->FlushPending();
      }
      if (this->State != Gap)
      {
        this->GapStart = ta;
        this->State = Gap;
      }
      return;
    }

    // A balanced tree rather than a running min/max: independent operations.
    const double lo = std::min(std::min(std::min(v[0], v[1]), std::min(v[2], v[3])),
      std::min(std::min(v[4], v[5]), std::min(v[6], v[7])));
    const double hi = std::max(std::max(std::max(v[0], v[1]), std::max(v[2], v[3])),
      std::max(std::max(v[4], v[5]), std::max(v[6], v[7])));

    // A constant cell (all vertex values equal, common in CT air): the
    // general path below would find c1 = c2 = c3 = 0 (of either sign),
    // noise 0, no extremal point and one constant interval ending at c0,
    // which is v[0] + (+-0), i.e. v[0] itself unless v[0] is -0.0 (left to
    // the general path). So the same samples, without the cubic.
    if (lo == hi && (v[0] != 0.0 || !std::signbit(v[0])))
    {
      this->StartRun(ta, v[0]);
      this->Interval(tb, v[0], 0, false);
      return;
    }

    const Cubic c = RayCellCubicU(v, p0, dp);
    this->StartRun(ta, c.c0);
    const double noise = kFlatNoise * (hi - lo);

    // Monotonicity is decided on q(u) = s(u) - c0, which carries no offset,
    // so that its rounding stays relative to the cell's value range.
    auto q = [&c](double u) { return ((c.c3 * u + c.c2) * u + c.c1) * u; };
    const double a1 = std::fabs(c.c1);
    const double a2 = std::fabs(c.c2);
    const double a3 = std::fabs(c.c3);
    double tPrev = ta;
    double qPrev = 0.0;
    double uPrev = 0.0;
    // |s'(u) - c1| <= 2 |c2| + 3 |c3| on [0, 1]: when |c1| is larger, s' has
    // no root there and the quadratic need not be solved (most cells of a
    // smooth field).
    if (a1 + a2 + a3 > noise && !(a1 > 2.0 * a2 + 3.0 * a3))
    {
      std::array<double, 2> roots;
      const int n = ExtremalPoints(c, 0.0, 1.0, roots);
      const double len = tb - ta;
      for (int k = 0; k < n; ++k)
      {
        const double t = ta + roots[k] * len;
        // An extremum that does not map to a depth strictly inside the
        // piece is below the depth resolution: its amplitude is rounding.
        if (t > tPrev && t < tb)
        {
          const double qk = q(roots[k]);
          const int dir = Monotonicity(qk - qPrev, noise);
          this->Subdivide(c, ta, len, uPrev, qPrev, roots[k], qk, dir);
          this->Interval(t, c.c0 + qk, dir, true);
          tPrev = t;
          qPrev = qk;
          uPrev = roots[k];
        }
      }
    }
    const double qEnd = (c.c3 + c.c2) + c.c1;
    const int dir = Monotonicity(qEnd - qPrev, noise);
    this->Subdivide(c, ta, tb - ta, uPrev, qPrev, 1.0, qEnd, dir);
    this->Interval(tb, c.c0 + qEnd, dir, false);
  }

  void Finish(double tExit)
  {
    if (this->State == Valid)
    {
      this->FlushPending();
    }
    else if (this->State == Gap)
    {
      this->W.PutGap(this->GapStart, tExit);
    }
    this->W.Flush();
  }

private:
  // The first valid piece after the patch entry or a gap starts a run at
  // (ta, value).
  void StartRun(double ta, double value)
  {
    if (this->State != Valid)
    {
      if (this->State == Gap)
      {
        this->W.PutGap(this->GapStart, ta);
      }
      this->W.Put(ta, value);
      this->TS = ta;
      this->VS = value;
      this->Lo = value;
      this->Hi = value;
      this->Mixed = false;
      this->N = 0;
      this->D = 0;
      this->State = Valid;
    }
  }

  /// Inside one cell the field along the ray is a cubic, but preintegration
  /// treats every segment as a linear ramp. A monotone piece whose value
  /// change exceeds tol.range is therefore cut at the values
  /// q0 + k (q1 - q0) / m, m = ceil(|q1 - q0| / tol.range) (at most
  /// kMaxSubdivision pieces), so that the value range between consecutive
  /// samples never exceeds tol.range, within cells too. Without this, a
  /// steep cell (an air-to-bone edge in CT) is one long ramp whatever the
  /// tolerances, and its error does not shrink with them. The cut points are
  /// found by safeguarded Newton steps on the monotone cubic.
  void Subdivide(
    const Cubic& c, double ta, double len, double u0, double q0, double u1, double q1, int dir)
  {
    const double delta = q1 - q0;
    if (dir == 0 || !(std::fabs(delta) > this->Tol.range) || !(this->Tol.range > 0.0))
    {
      return;
    }
    if (this->Tol.transparency &&
      !this->Tol.transparency->RangeHasOpacity(c.c0 + std::min(q0, q1), c.c0 + std::max(q0, q1)))
    {
      return; // a monotone piece: its values lie between those of its ends
    }
    // Cut points are found to within kCutTolerance of a step in value, so
    // steps are planned that much smaller: every piece stays within
    // tol.range.
    const double pieces = std::min(kMaxSubdivision,
      std::ceil(std::fabs(delta) / (this->Tol.range * (1.0 - 2.0 * kCutTolerance))));
    const int m = static_cast<int>(pieces);
    const double valueTolerance = kCutTolerance * std::fabs(delta) / m;
    double lo = u0;
    double tLast = ta + u0 * len;
    for (int k = 1; k < m; ++k)
    {
      const double target = q0 + delta * (static_cast<double>(k) / m);
      // Bracket [lo, hi] with (q - target) changing sign; q is monotone.
      double a = lo;
      double b = u1;
      double u = a + (b - a) * (static_cast<double>(1) / (m - k + 1));
      for (int it = 0; it < 40; ++it)
      {
        const double f = ((c.c3 * u + c.c2) * u + c.c1) * u - target;
        if ((f < 0.0) == (delta > 0.0))
        {
          a = u;
        }
        else
        {
          b = u;
        }
        const double slope = (3.0 * c.c3 * u + 2.0 * c.c2) * u + c.c1;
        double next = slope != 0.0 ? u - f / slope : 0.5 * (a + b);
        if (!(next > a && next < b))
        {
          next = 0.5 * (a + b); // Newton left the bracket: bisect
        }
        // A cut point only has to split the value change about evenly (the
        // sample's value is computed where the point lands): stop when the
        // value is within kCutTolerance of a step of its target, which
        // Newton from the linear guess reaches in one or two steps.
        if (std::fabs(f) <= valueTolerance || b - a <= 1e-9)
        {
          break;
        }
        u = next;
      }
      const double t = ta + u * len;
      if (!(t > tLast && t < ta + u1 * len))
      {
        continue; // below the depth resolution
      }
      const double qu = ((c.c3 * u + c.c2) * u + c.c1) * u;
      this->Interval(t, c.c0 + qu, dir, false);
      tLast = t;
      lo = u;
    }
  }

  // Written as selects rather than branches (see SampleWriter).
  void Interval(double tQ, double vQ, int dir, bool forced)
  {
    const bool compatible = (!this->Mixed) & ((this->D == 0) | (dir == 0) | (this->D == dir));
    const bool deep = tQ - this->TS <= this->Tol.depth;
    const bool fits =
      (this->N < this->Tol.num) & deep & (std::fabs(vQ - this->VS) <= this->Tol.range);
    // N == 0: [S, P] is empty (a run just started), nothing to emit.
    bool emit = (this->N > 0) & (this->PForced | !compatible | !fits);
    const double lo = std::min(this->Lo, vQ);
    const double hi = std::max(this->Hi, vQ);
    bool mixed = this->Mixed;
    if (emit && deep && this->Tol.transparency && !this->Tol.transparency->RangeHasOpacity(lo, hi))
    {
      // [S, Q] is transparent throughout: merge whatever the other rules
      // say; it may now be non-monotone (through P, an extremum).
      emit = false;
      mixed = mixed | this->PForced | !compatible;
    }
    this->W.Put(this->TP, this->VP, emit);
    this->TS = emit ? this->TP : this->TS;
    this->VS = emit ? this->VP : this->VS;
    this->Lo = emit ? std::min(this->VP, vQ) : lo;
    this->Hi = emit ? std::max(this->VP, vQ) : hi;
    this->Mixed = (!emit) & mixed;
    this->N = emit ? 1 : this->N + 1;
    this->D = (emit | (this->D == 0)) ? dir : this->D;
    this->TP = tQ;
    this->VP = vQ;
    this->PForced = forced;
  }

  void FlushPending()
  {
    this->W.Put(this->TP, this->VP, this->N > 0);
    this->N = 0;
  }

  SampleWriter W;
  AdaptiveTolerances Tol;
  RunState State = None;
  double GapStart = 0.0;
  double TS = 0.0;
  double VS = 0.0;
  double TP = 0.0;
  double VP = 0.0;
  // The value range of [S, P], and whether it is not monotone (merged
  // through an extremum inside a transparent range).
  double Lo = 0.0;
  double Hi = 0.0;
  bool Mixed = false;
  bool PForced = false;
  int N = 0;
  int D = 0;
};

/// The smallest k (an integer-valued double) with k * step > t.
inline double FirstMultipleAbove(double t, double step)
{
  double k = std::floor(t / step);
  // The quotient is rounded: correct k by whole steps so that the result is
  // exact for the depths double(k) * step actually used.
  while (k * step <= t)
  {
    k += 1.0;
  }
  while ((k - 1.0) * step > t)
  {
    k -= 1.0;
  }
  return k;
}

/// The uniform sampler's per-cell work.
class UniformBuilder
{
public:
  UniformBuilder(SampleList& out, const ClippedRay& r, double step)
    : W(out)
    , Dir(r.dir)
    , TExit(r.tExit)
    , Step(step)
  {
    // Beyond 2^52 multiples, k + 1 and k would round to the same depth.
    const double lim = 4503599627370496.0;
    this->Active = step > 0.0 && std::isfinite(step) && std::fabs(r.tEnter) / step < lim &&
      std::fabs(r.tExit) / step < lim;
    if (this->Active)
    {
      this->K = FirstMultipleAbove(r.tEnter, step);
      this->TK = this->K * step;
    }
    else
    {
      this->TK = kInf;
    }
  }

  void operator()(
    double ta, double tb, const CellValues& v, bool valid, const Point3& p0, const Point3& dp)
  {
    if (!valid)
    {
      if (this->State == Valid)
      {
        this->W.Put(ta, this->VEnd);
      }
      if (this->State != Gap)
      {
        this->GapStart = ta;
        this->State = Gap;
      }
      if (this->Active && this->TK <= tb)
      {
        this->K = FirstMultipleAbove(tb, this->Step);
        this->TK = this->K * this->Step;
      }
      return;
    }
    if (this->State != Valid)
    {
      if (this->State == Gap)
      {
        this->W.PutGap(this->GapStart, ta);
      }
      this->W.Put(ta, Trilinear(v, p0[0], p0[1], p0[2]));
      this->State = Valid;
    }
    while (this->TK <= tb && this->TK < this->TExit)
    {
      const double dt = this->TK - ta;
      const double x = p0[0] + dt * this->Dir[0];
      const double y = p0[1] + dt * this->Dir[1];
      const double z = p0[2] + dt * this->Dir[2];
      this->W.Put(this->TK, Trilinear(v, x, y, z));
      this->K += 1.0;
      this->TK = this->K * this->Step;
    }
    this->VEnd = Trilinear(v, p0[0] + dp[0], p0[1] + dp[1], p0[2] + dp[2]);
  }

  void Finish()
  {
    if (this->State == Valid)
    {
      this->W.Put(this->TExit, this->VEnd);
    }
    else if (this->State == Gap)
    {
      this->W.PutGap(this->GapStart, this->TExit);
    }
    this->W.Flush();
  }

private:
  SampleWriter W;
  Point3 Dir;
  double TExit;
  double Step;
  bool Active = false;
  double K = 0.0;
  double TK = kInf;
  RunState State = None;
  double GapStart = 0.0;
  double VEnd = 0.0;
};

} // namespace detail

template <typename T>
void SampleAdaptive(const PatchView<T>& patch, const IndexRay& ray, double tMin, double tMax,
  const AdaptiveTolerances& tol, SampleList& out)
{
  detail::ClippedRay r;
  if (!detail::ClipRay(patch.cells, ray, tMin, tMax, r))
  {
    return;
  }
  detail::AdaptiveBuilder b(out, tol);
  detail::WalkCells(patch, r, b);
  b.Finish(r.tExit);
}

template <typename T>
void SampleUniform(const PatchView<T>& patch, const IndexRay& ray, double tMin, double tMax,
  double step, SampleList& out)
{
  detail::ClippedRay r;
  if (!detail::ClipRay(patch.cells, ray, tMin, tMax, r))
  {
    return;
  }
  detail::UniformBuilder b(out, r, step);
  detail::WalkCells(patch, r, b);
  b.Finish();
}

// Instantiated once, in PatchSampler.cxx, for the scalar types VTK arrays
// use, so that translation units that only call the samplers do not compile
// them again.
#define apv_PatchSampler_EXTERN(T)                                                                 \
  extern template void SampleAdaptive<T>(                                                          \
    const PatchView<T>&, const IndexRay&, double, double, const AdaptiveTolerances&, SampleList&); \
  extern template void SampleUniform<T>(                                                           \
    const PatchView<T>&, const IndexRay&, double, double, double, SampleList&)
apv_PatchSampler_EXTERN(char);
apv_PatchSampler_EXTERN(signed char);
apv_PatchSampler_EXTERN(unsigned char);
apv_PatchSampler_EXTERN(short);
apv_PatchSampler_EXTERN(unsigned short);
apv_PatchSampler_EXTERN(int);
apv_PatchSampler_EXTERN(unsigned int);
apv_PatchSampler_EXTERN(long);
apv_PatchSampler_EXTERN(unsigned long);
apv_PatchSampler_EXTERN(long long);
apv_PatchSampler_EXTERN(unsigned long long);
apv_PatchSampler_EXTERN(float);
apv_PatchSampler_EXTERN(double);
#undef apv_PatchSampler_EXTERN

} // namespace apv

#endif
