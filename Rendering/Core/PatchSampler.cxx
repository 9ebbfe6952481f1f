// SPDX-License-Identifier: BSD-3-Clause
#include "PatchSampler.h"

#include "ExtremalPoints.h"
#include "Inline.h"
#include "RayCellCubic.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <type_traits>

namespace apv
{
namespace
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

/// The most pieces one monotone piece of a cell is cut into (by value
/// steps, or by the error bound): bounds the samples per cell when the
/// tolerance is tiny against the cell's variation.
constexpr int kMaxSubdivision = 64;

/// How far from its target value a cut point of the paper criterion's
/// subdivision may land, as a fraction of the value step between cuts.
constexpr double kCutTolerance = 1e-3;

/// The most steps a patch is crossed in without a cell walk (a bound for
/// the conversion to int; a patch has far fewer cells along a ray).
constexpr int kMaxPatchSteps = 1 << 20;

/// The most intermediate points one error-bounded interval keeps (the
/// deviation of each from the interval's chord is checked at every merge).
constexpr int kMaxMergedPoints = 32;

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

  /// A new run: nothing to compare the next depth with.
  void Reset() { this->Last = -kInf; }

  /// Appends (t, v) if `keep` and t is beyond the last appended depth of the
  /// run (a last guard against rounding ties).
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

/// The smallest and the largest of a cell's vertex values: a balanced tree
/// rather than a running min/max (independent operations).
inline void VertexRange(const CellValues& v, double& lo, double& hi)
{
  lo = std::min(std::min(std::min(v[0], v[1]), std::min(v[2], v[3])),
    std::min(std::min(v[4], v[5]), std::min(v[6], v[7])));
  hi = std::max(std::max(std::max(v[0], v[1]), std::max(v[2], v[3])),
    std::max(std::max(v[4], v[5]), std::max(v[6], v[7])));
}

/// The trilinear field of `volume` at index-space point p, interpolated in
/// the cell of `box` that holds it (clamped into the box, so a point that
/// rounding put a hair outside is taken from the nearest cell).
template <typename T>
APV_ALWAYS_INLINE double FieldAt(const PatchView<T>& volume, const PatchBox& box, const double p[3])
{
  std::ptrdiff_t offset = 0;
  double f[3];
  for (int a = 0; a < 3; ++a)
  {
    // Truncation is the floor here: the point lies in the box, at most a
    // rounding hair below its lower face (which truncation maps to 0, and
    // the clamp takes to the box anyway).
    int c = static_cast<int>(p[a]);
    c = c < box.firstCell[a] ? box.firstCell[a] : c;
    const int last = box.firstCell[a] + box.cells[a] - 1;
    c = c > last ? last : c;
    f[a] = p[a] - c;
    offset += static_cast<std::ptrdiff_t>(c) * volume.strides[a];
  }
  const T* b = volume.values + offset;
  const std::ptrdiff_t s0 = volume.strides[0], s1 = volume.strides[1], s2 = volume.strides[2];
  const double v0 = static_cast<double>(b[0]), v1 = static_cast<double>(b[s0]);
  const double v2 = static_cast<double>(b[s1]), v3 = static_cast<double>(b[s0 + s1]);
  const double v4 = static_cast<double>(b[s2]), v5 = static_cast<double>(b[s0 + s2]);
  const double v6 = static_cast<double>(b[s1 + s2]), v7 = static_cast<double>(b[s0 + s1 + s2]);
  const double e00 = v0 + f[0] * (v1 - v0);
  const double e10 = v2 + f[0] * (v3 - v2);
  const double e01 = v4 + f[0] * (v5 - v4);
  const double e11 = v6 + f[0] * (v7 - v6);
  const double f0 = e00 + f[1] * (e10 - e00);
  const double f1 = e01 + f[1] * (e11 - e01);
  return f0 + f[2] * (f1 - f0);
}

/// The cell (along axis a, within [first, last]) that a walk stepping at
/// the crossing times RayAxes::Crossing is in at time t (a walk steps when
/// the crossing time is at most the current time), starting from a guess
/// next to it.
inline double ConsistentCell(const RayAxes& r, int a, double c, int first, int last, double t)
{
  if (r.Step[a] > 0)
  {
    while (c < last && r.Crossing(a, c + 1.0) <= t)
    {
      c += 1.0;
    }
    while (c > first && r.Crossing(a, c) > t)
    {
      c -= 1.0;
    }
  }
  else if (r.Step[a] < 0)
  {
    while (c > first && r.Crossing(a, c) <= t)
    {
      c -= 1.0;
    }
    while (c < last && r.Crossing(a, c + 1.0) > t)
    {
      c += 1.0;
    }
  }
  return c;
}

/// The 3D DDA over the cells of `box` (a box of `volume`'s cells, in the
/// volume's index space) along the piece [tEnter, tExit] of the ray, which
/// must lie in the box. Calls visit(ta, tb, values, valid, p0, dp) for
/// every piece of positive length, in order: values are the cell's vertex
/// values, valid says they are all finite, p0 is the piece's start in the
/// cell's local coordinates and dp its displacement (so the piece is
/// p0 + u dp, u in [0, 1]). The pieces tile [tEnter, tExit] exactly: each
/// starts where the previous one ended, the last ends at tExit. Returns the
/// number of pieces.
/// CheckFinite false: the caller knows every value of the box is finite
/// (PatchStatistics::NonFinite), and valid is always true.
template <bool CheckFinite = true, typename T, typename Visitor>
std::uint64_t WalkCells(const PatchView<T>& volume, const PatchBox& box, const RayAxes& r,
  double tEnter, double tExit, Visitor& visit)
{
  const std::array<std::ptrdiff_t, 3>& st = volume.strides;
  std::ptrdiff_t off[8];
  for (int c = 0; c < 8; ++c)
  {
    off[c] = ((c & 1) ? st[0] : 0) + ((c & 2) ? st[1] : 0) + ((c & 4) ? st[2] : 0);
  }

  int cell[3];
  int lastCell[3]; // no crossing out of this cell along the axis (tExit ends it)
  double oc[3];    // origin relative to the current cell's corner
  double bound[3]; // the index coordinate of the next face crossed along the axis
  for (int a = 0; a < 3; ++a)
  {
    const double p = r.Origin[a] + tEnter * r.Direction[a];
    const int first = box.firstCell[a];
    const int last = first + box.cells[a] - 1;
    // On a boundary, take the cell the ray goes into; clamping absorbs
    // entry points that rounding put just outside the box.
    double c = r.Step[a] < 0 ? std::ceil(p) - 1.0 : std::floor(p);
    c = std::min(std::max(c, static_cast<double>(first)), static_cast<double>(last));
    // Then the cell a walk from further back would be in at tEnter, by the
    // same crossing times it steps at (RayGeometry.h): the position, which
    // rounds differently, may put the ray a hair on the other side of a
    // face it crosses at tEnter. So a walk restarted at a patch face has
    // the very pieces of one that went on.
    c = ConsistentCell(r, a, c, first, last, tEnter);
    cell[a] = static_cast<int>(c);
    lastCell[a] = r.Step[a] > 0 ? last : r.Step[a] < 0 ? first : cell[a];
    oc[a] = r.Origin[a] - c;
    bound[a] = r.Step[a] > 0 ? c + 1.0 : c;
  }
  // The t at which the ray leaves the current cell across axis a: the same
  // expression as every other crossing (RayGeometry.h); infinite on the
  // box's last cell along the axis, whose exit is tExit.
  auto crossing = [&](int a) -> double
  { return cell[a] != lastCell[a] ? r.Crossing(a, bound[a]) : kInf; };
  double tNext[3] = { crossing(0), crossing(1), crossing(2) };

  const T* base = volume.values + cell[0] * st[0] + cell[1] * st[1] + cell[2] * st[2];
  CellValues v;
  for (int c = 0; c < 8; ++c)
  {
    v[c] = static_cast<double>(base[off[c]]);
  }
  bool valid = !CheckFinite || AllFinite<T>(v);

  // The four vertices with bit `a` clear, per axis: after a single step along
  // a, the vertices of the face shared with the previous cell are moved
  // instead of being loaded and converted again.
  static constexpr int kLow[3][4] = { { 0, 2, 4, 6 }, { 0, 1, 4, 5 }, { 0, 1, 2, 3 } };

  std::uint64_t pieces = 0;
  double tCur = tEnter;
  for (;;)
  {
    const double tAxis = std::min(tNext[0], std::min(tNext[1], tNext[2]));
    const bool last = !(tAxis < tExit);
    const double tEnd = last ? tExit : tAxis;
    if (tEnd > tCur)
    {
      const double len = tEnd - tCur;
      Point3 p0;
      Point3 dp;
      for (int a = 0; a < 3; ++a)
      {
        p0[a] = oc[a] + tCur * r.Direction[a];
        dp[a] = len * r.Direction[a];
      }
      visit(tCur, tEnd, v, valid, p0, dp);
      ++pieces;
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
        cell[a] += r.Step[a];
        oc[a] = r.Origin[a] - cell[a]; // from the cell, not accumulated: restarts agree
        bound[a] += r.Step[a];
        base += r.Step[a] * st[a];
        tNext[a] = crossing(a);
        ++stepped;
        axis = a;
      }
    }
    if (stepped == 1)
    {
      const int m = 1 << axis;
      const int* low = kLow[axis];
      if (r.Step[axis] > 0)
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
    valid = !CheckFinite || AllFinite<T>(v);
  }
  return pieces;
}

/// +1, -1 or 0 (constant within the cell's rounding noise).
inline int Monotonicity(double delta, double noise)
{
  return (delta > noise) - (delta < -noise);
}

/// Where a builder is along a run: before the first valid piece, in a run of
/// valid pieces, or in a run of empty (non-finite) cells.
enum RunState
{
  None,
  Valid,
  Gap
};

/// The state both builders share: the writer, and whether the samples are
/// in a valid stretch or in a gap (and since when). Begin() starts a run;
/// a run's first valid value is its entry sample.
class RunBuilder
{
protected:
  explicit RunBuilder(SampleList& out)
    : W(out)
  {
  }

  void BeginRun()
  {
    this->W.Reset();
    this->State = None;
  }

  /// Entering a stretch of empty cells at ta.
  void EnterGap(double ta)
  {
    if (this->State != Gap)
    {
      this->GapStart = ta;
      this->State = Gap;
    }
  }

  /// Leaving the gap (or the run's start) at ta with value `value`: the gap
  /// marker, then the first valid sample. Returns true if a stretch began.
  bool ResumeAt(double ta, double value)
  {
    if (this->State == Valid)
    {
      return false;
    }
    if (this->State == Gap)
    {
      this->W.PutGap(this->GapStart, ta);
    }
    this->W.Put(ta, value);
    this->State = Valid;
    return true;
  }

  SampleWriter W;
  RunState State = None;
  double GapStart = 0.0;
};

/// The adaptive sampler's per-cell work and the streaming merge of
/// intervals along the ray.
///
/// Merge state: S = (StartDepth, StartValue) is the last emitted sample
/// (the start of the merged interval being built), P = (PendingDepth,
/// PendingValue) its current end (pending: it is removed if the next
/// interval can be merged), Merged the number of cell intervals merged into
/// [S, P]. Paper criterion: Direction is their common monotonicity (0 while
/// all are constant), and P is forced (PendingForced, never removed) when
/// it is an extremal point. Error criterion: the intermediate points of
/// [S, P] are kept (their deviation from the chord of a longer interval is
/// part of its error bound), with the largest deviation bound of the pieces
/// between them.
///
/// ErrorBound: the error criterion (compiled apart, so that neither
/// criterion's per-cell code branches on the other).
/// The tolerances as the samplers read them (PatchSampler.h): a Depth,
/// Range or Error that is negative or NaN is 0, and a Number below 1 is 1.
/// (Found by the fuzzer: an Error of -inf ended a patch's list at its
/// entry, so the rest of the ray was lost.)
inline AdaptiveTolerances InRange(AdaptiveTolerances tol)
{
  const auto nonNegative = [](double x) { return x > 0.0 ? x : 0.0; }; // NaN gives 0
  tol.Depth = nonNegative(tol.Depth);
  tol.Range = nonNegative(tol.Range);
  tol.Error = nonNegative(tol.Error);
  tol.Number = std::max(tol.Number, 1);
  return tol;
}

template <bool ErrorBound>
class AdaptiveBuilder : public RunBuilder
{
public:
  static constexpr bool ErrorMode = ErrorBound;

  AdaptiveBuilder(SampleList& out, const AdaptiveTolerances& tol)
    : RunBuilder(out)
    , Tol(InRange(tol))
    , MaxMerge(std::min(this->Tol.Number, kMaxMergedPoints))
  {
  }

  void Begin() { this->BeginRun(); }

  /// The transfer function's sensitivity over the values of the patch being
  /// walked (TransferFunctionTable::Sensitivity of its range): the field in
  /// any of its cells lies in that range. Error criterion only.
  void SetPatchSensitivity(double sensitivity) { this->PatchSensitivity = sensitivity; }

  APV_ALWAYS_INLINE void operator()(
    double ta, double tb, const CellValues& v, bool valid, const Point3& p0, const Point3& dp)
  {
    if (!valid)
    {
      this->InvalidCell(ta);
      return;
    }
    if constexpr (ErrorMode)
    {
      this->ErrorBoundedCell(ta, tb, v, p0, dp);
      return;
    }

    double lo, hi;
    VertexRange(v, lo, hi);

    // A constant cell (all vertex values equal, common in CT air): the
    // general path below would find c1 = c2 = c3 = 0 (of either sign),
    // noise 0, no extremal point and one constant interval ending at c0,
    // which is v[0] + (+-0), i.e. v[0] itself unless v[0] is -0.0 (left to
    // the general path). So the same samples, without the cubic.
    if (lo == hi && (v[0] != 0.0 || !std::signbit(v[0])))
    {
      this->StartRun(ta, v[0]);
      this->Piece(tb, v[0], 0, false, 0.0, 0.0);
      return;
    }

    const Cubic c = RayCellCubicU(v, p0, dp);
    this->StartRun(ta, c.c0);
    const double noise = kFlatNoise * (hi - lo);
    const double qEnd = c.Change(1.0);

    // Monotonicity is decided on Change(u) = s(u) - c0, which carries no offset,
    // so that its rounding stays relative to the cell's value range.
    const double a1 = std::fabs(c.c1);
    const double a2 = std::fabs(c.c2);
    const double a3 = std::fabs(c.c3);
    double tPrev = ta;
    double qPrev = 0.0;
    double uPrev = 0.0;
    const double len = tb - ta;
    // |s'(u) - c1| <= 2 |c2| + 3 |c3| on [0, 1]: when |c1| is larger, s' has
    // no root there and the quadratic need not be solved (most cells of a
    // smooth field).
    if (a1 + a2 + a3 > noise && !(a1 > 2.0 * a2 + 3.0 * a3))
    {
      std::array<double, 2> roots;
      const int n = ExtremalPoints(c, 0.0, 1.0, roots);
      for (int k = 0; k < n; ++k)
      {
        const double t = ta + roots[k] * len;
        // An extremum that does not map to a depth strictly inside the
        // piece is below the depth resolution: its amplitude is rounding.
        if (t > tPrev && t < tb)
        {
          const double qk = c.Change(roots[k]);
          const int dir = Monotonicity(qk - qPrev, noise);
          this->MonotonePiece(c, ta, len, uPrev, qPrev, roots[k], qk, t, dir, true);
          tPrev = t;
          qPrev = qk;
          uPrev = roots[k];
        }
      }
    }
    const int dir = Monotonicity(qEnd - qPrev, noise);
    this->MonotonePiece(c, ta, len, uPrev, qPrev, 1.0, qEnd, tb, dir, false);
  }

  /// The piece [tEnter, tExit] of a patch crossed in `steps` equal steps
  /// without visiting its cells, the field on each step within `deviation`
  /// of its chord, and the transfer function's sensitivity over the patch's
  /// values `sensitivity`; the run starts at (tEnter, field(tEnter)) if it
  /// has not yet. `field(t)`: the value at depth t; at tEnter it is read
  /// only when the patch starts a stretch (inside one the entry is no
  /// sample).
  template <typename Field>
  void SteppedPatch(double tEnter, double tExit, int steps, const Field& field, double deviation,
    double sensitivity)
  {
    if (this->State != Valid)
    {
      this->StartRun(tEnter, field(tEnter));
    }
    const double len = tExit - tEnter;
    double tPrev = tEnter;
    for (int k = 1; k < steps; ++k)
    {
      const double t = tEnter + len * (static_cast<double>(k) / steps);
      if (t > tPrev) // below the depth resolution otherwise
      {
        this->Piece(t, field(t), 0, false, deviation, sensitivity);
        tPrev = t;
      }
    }
    this->Piece(tExit, field(tExit), 0, false, deviation, sensitivity);
  }

  /// Ends the run at tExit: flushes the pending end, or marks a gap that
  /// reaches the exit.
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
    this->State = None;
    this->W.Flush();
  }

  /// Hands the samples collected so far to the caller's vector.
  void Flush() { this->W.Flush(); }

private:
  // The first valid piece after the run's start or a gap starts a stretch
  // at (ta, value).
  APV_ALWAYS_INLINE void StartRun(double ta, double value)
  {
    if (this->ResumeAt(ta, value))
    {
      this->StartDepth = ta;
      this->StartValue = value;
      this->Lo = value;
      this->Hi = value;
      this->Mixed = false;
      this->Merged = 0;
      this->Direction = 0;
      this->PieceDeviation = 0.0;
      this->MergedSensitivity = 0.0;
    }
  }

  /// The monotone piece of a cell's cubic from u0 (q0) to u1 (q1), which
  /// ends at depth t1, forced to be kept at its end when that is an
  /// extremal point (paper criterion).
  void MonotonePiece(const Cubic& c, double ta, double len, double u0, double q0, double u1,
    double q1, double t1, int dir, bool extremum)
  {
    this->Subdivide(c, ta, len, u0, q0, u1, q1, dir);
    this->Piece(t1, c.c0 + q1, dir, extremum, 0.0, 0.0);
  }

  /// How far the cubic strays from its chord over [a, b] (cell parameter):
  /// e(u) = Change(u) - chord(u) = (u - a)(u - b)(c3 (u + a + b) + c2), so
  /// |e| <= (b - a)^2 / 4 * max |c3 (u + a + b) + c2| over [a, b], a linear
  /// function: its larger end.
  static double ChordBound(const Cubic& c, double a, double b)
  {
    const double w = b - a;
    const double ends =
      std::max(std::fabs(c.c3 * (2.0 * a + b) + c.c2), std::fabs(c.c3 * (a + 2.0 * b) + c.c2));
    return 0.25 * w * w * ends;
  }

  /// A cell with a non-finite vertex: the stretch so far ends, a gap
  /// starts (or goes on).
  void InvalidCell(double ta)
  {
    if (this->State == Valid)
    {
      this->FlushPending();
    }
    this->EnterGap(ta);
  }

  /// Error criterion: the cell's piece [ta, tb] as one piece if its bound
  /// passes (the common case, kept short: the cubic, its chord bound, the
  /// merge); otherwise SplitCell. The field of every cell of the patch lies
  /// in the patch's range, so the patch's sensitivity serves all of them
  /// (measured on RM: no more samples for the same PSNR than a query per
  /// cell, and none of its cost).
  APV_ALWAYS_INLINE void ErrorBoundedCell(
    double ta, double tb, const CellValues& v, const Point3& p0, const Point3& dp)
  {
    const Cubic c = RayCellCubicU(v, p0, dp);
    if (this->State != Valid)
    {
      this->StartRun(ta, c.c0);
    }
    const double sensitivity = this->PatchSensitivity;
    const double whole = ChordBound(c, 0.0, 1.0);
    if (whole * sensitivity <= this->Tol.Error)
    {
      this->ErrorBoundedMerge(tb, c.c0 + c.Change(1.0), whole, sensitivity);
      return;
    }
    this->SplitCell(c, ta, tb, v);
  }

  /// Error criterion, a cell whose bound does not pass as one piece: cut at
  /// its extremal points (the monotone pieces stray far less from their
  /// chords) and each piece into the fewest equal parts whose bounds pass
  /// (a part's bound falls with the square of its length), at most
  /// kMaxSubdivision.
#if defined(__GNUC__) || defined(__clang__)
  __attribute__((noinline))
#endif
  void
  SplitCell(const Cubic& c, double ta, double tb, const CellValues& v)
  {
    const double sensitivity = this->PatchSensitivity;
    const double error = this->Tol.Error;
    double lo, hi;
    VertexRange(v, lo, hi);
    const double noise = kFlatNoise * (hi - lo);
    const double len = tb - ta;
    double breaks[3];
    double depths[3];
    int pieces = 0;
    const double a1 = std::fabs(c.c1), a2 = std::fabs(c.c2), a3 = std::fabs(c.c3);
    if (a1 + a2 + a3 > noise && !(a1 > 2.0 * a2 + 3.0 * a3))
    {
      std::array<double, 2> roots;
      const int n = ExtremalPoints(c, 0.0, 1.0, roots);
      double tPrev = ta;
      for (int k = 0; k < n; ++k)
      {
        const double t = ta + roots[k] * len;
        if (t > tPrev && t < tb)
        {
          breaks[pieces] = roots[k];
          depths[pieces++] = t;
          tPrev = t;
        }
      }
    }
    breaks[pieces] = 1.0;
    depths[pieces++] = tb;
    double u0 = 0.0;
    for (int p = 0; p < pieces; ++p)
    {
      const double u1 = breaks[p];
      const double bound = ChordBound(c, u0, u1);
      int parts = 1;
      if (bound * sensitivity > error)
      {
        // A part's bound falls about with the square of its length, not
        // exactly (its ends move the linear factor): more parts until every
        // part's own bound passes, at most kMaxSubdivision.
        const double needed = std::ceil(std::sqrt(bound * sensitivity / error));
        parts = needed < kMaxSubdivision ? static_cast<int>(needed) : kMaxSubdivision;
        while (parts < kMaxSubdivision)
        {
          bool pass = true;
          for (int k = 0; k < parts && pass; ++k)
          {
            const double a = u0 + (u1 - u0) * (static_cast<double>(k) / parts);
            const double b =
              k + 1 == parts ? u1 : u0 + (u1 - u0) * (static_cast<double>(k + 1) / parts);
            pass = ChordBound(c, a, b) * sensitivity <= error;
          }
          if (pass)
          {
            break;
          }
          ++parts;
        }
      }
      double uPrev = u0;
      for (int k = 1; k <= parts; ++k)
      {
        const bool last = k == parts;
        const double u = last ? u1 : u0 + (u1 - u0) * (static_cast<double>(k) / parts);
        const double t = last ? depths[p] : ta + u * len;
        this->ErrorBoundedMerge(t, c.c0 + c.Change(u), ChordBound(c, uPrev, u), sensitivity);
        uPrev = u;
      }
      u0 = u1;
    }
  }

  /// Inside one cell the field along the ray is a cubic, but preintegration
  /// treats every segment as a linear ramp. Paper criterion: a monotone
  /// piece whose value change exceeds tol.Range is therefore cut at the
  /// values q0 + k (q1 - q0) / m, m = ceil(|q1 - q0| / tol.Range) (at most
  /// kMaxSubdivision pieces), so that the value range between consecutive
  /// samples never exceeds tol.Range, within cells too. Without this, a
  /// steep cell (an air-to-bone edge in CT) is one long ramp whatever the
  /// tolerances, and its error does not shrink with them. The cut points are
  /// found by safeguarded Newton steps on the monotone cubic.
  void Subdivide(
    const Cubic& c, double ta, double len, double u0, double q0, double u1, double q1, int dir)
  {
    const double delta = q1 - q0;
    if (dir == 0 || !(std::fabs(delta) > this->Tol.Range) || !(this->Tol.Range > 0.0))
    {
      return;
    }
    if (this->Tol.TransferFunction &&
      !this->Tol.TransferFunction->RangeHasOpacity(
        c.c0 + std::min(q0, q1), c.c0 + std::max(q0, q1)))
    {
      return; // a monotone piece: its values lie between those of its ends
    }
    // Cut points are found to within kCutTolerance of a step in value, so
    // steps are planned that much smaller: every piece stays within
    // tol.Range.
    const double pieces = std::min(static_cast<double>(kMaxSubdivision),
      std::ceil(std::fabs(delta) / (this->Tol.Range * (1.0 - 2.0 * kCutTolerance))));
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
        const double f = c.Change(u) - target;
        if ((f < 0.0) == (delta > 0.0))
        {
          a = u;
        }
        else
        {
          b = u;
        }
        const double slope = c.Slope(u);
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
      const double qu = c.Change(u);
      this->Piece(t, c.c0 + qu, dir, false, 0.0, 0.0);
      tLast = t;
      lo = u;
    }
  }

  /// The next interval [P, Q] of the stream, ending at (tQ, vQ): merged
  /// into [S, P] or not, by the criterion. Paper criterion: `dir` is its
  /// monotonicity and `forced` keeps Q. Error criterion: the field on it
  /// departs from its chord by at most `deviation`, and the transfer
  /// function's sensitivity over its values (a range that holds vP) is at
  /// most `sensitivity`.
  APV_ALWAYS_INLINE void Piece(
    double tQ, double vQ, int dir, bool forced, double deviation, double sensitivity)
  {
    if constexpr (ErrorMode)
    {
      (void)dir;
      (void)forced;
      this->ErrorBoundedMerge(tQ, vQ, deviation, sensitivity);
    }
    else
    {
      (void)deviation;
      (void)sensitivity;
      this->PaperMerge(tQ, vQ, dir, forced);
    }
  }

  // Written as selects rather than branches (see SampleWriter).
  void PaperMerge(double tQ, double vQ, int dir, bool forced)
  {
    const bool compatible =
      (!this->Mixed) & ((this->Direction == 0) | (dir == 0) | (this->Direction == dir));
    const bool deep = tQ - this->StartDepth <= this->Tol.Depth;
    const bool fits = (this->Merged < this->Tol.Number) & deep &
      (std::fabs(vQ - this->StartValue) <= this->Tol.Range);
    // Merged == 0: [S, P] is empty (a stretch just started), nothing to emit.
    bool emit = (this->Merged > 0) & (this->PendingForced | !compatible | !fits);
    const double lo = std::min(this->Lo, vQ);
    const double hi = std::max(this->Hi, vQ);
    bool mixed = this->Mixed;
    if (emit && deep && this->Tol.TransferFunction &&
      !this->Tol.TransferFunction->RangeHasOpacity(lo, hi))
    {
      // [S, Q] is transparent throughout: merge whatever the other rules
      // say; it may now be non-monotone (through P, an extremum).
      emit = false;
      mixed = mixed | this->PendingForced | !compatible;
    }
    this->W.Put(this->PendingDepth, this->PendingValue, emit);
    this->StartDepth = emit ? this->PendingDepth : this->StartDepth;
    this->StartValue = emit ? this->PendingValue : this->StartValue;
    this->Lo = emit ? std::min(this->PendingValue, vQ) : lo;
    this->Hi = emit ? std::max(this->PendingValue, vQ) : hi;
    this->Mixed = (!emit) & mixed;
    this->Merged = emit ? 1 : this->Merged + 1;
    this->Direction = (emit | (this->Direction == 0)) ? dir : this->Direction;
    this->PendingDepth = tQ;
    this->PendingValue = vQ;
    this->PendingForced = forced;
  }

  APV_ALWAYS_INLINE void ErrorBoundedMerge(
    double tQ, double vQ, double deviation, double sensitivity)
  {
    // The value ranges of [S, P] and of [P, Q] both hold vP, so their union
    // is one interval and its sensitivity the larger of theirs (each bin it
    // touches is touched by one of them): no query here.
    const double mergedSensitivity = std::max(this->MergedSensitivity, sensitivity);
    const double tauQ = tQ - this->StartDepth;
    const double upsilonQ = vQ - this->StartValue;
    bool merge = this->Merged == 0;
    if (!merge && this->Merged < this->MaxMerge && tauQ <= this->Tol.Depth)
    {
      // The field on [S, Q] departs from the chord S-Q by at most the
      // largest departure of the intermediate points (the polyline through
      // them) plus the largest departure of a piece from its own chord.
      // Both sides times tauQ, so that no division is needed: a point at
      // (tau, upsilon) from S departs by |upsilon tauQ - upsilonQ tau| / tauQ.
      double points = 0.0;
      for (int k = 0; k < this->Merged; ++k)
      {
        points = std::max(points, std::fabs(this->Upsilon[k] * tauQ - upsilonQ * this->Tau[k]));
      }
      const double bound = points + std::max(this->PieceDeviation, deviation) * tauQ;
      merge = bound * mergedSensitivity <= this->Tol.Error * tauQ;
    }
    if (merge)
    {
      this->Tau[this->Merged] = tauQ;
      this->Upsilon[this->Merged] = upsilonQ;
      ++this->Merged;
      this->PieceDeviation = std::max(this->PieceDeviation, deviation);
      this->MergedSensitivity = mergedSensitivity;
    }
    else
    {
      // Keep P: it starts the next interval, whose first piece is [P, Q].
      this->W.Put(this->PendingDepth, this->PendingValue);
      this->StartDepth = this->PendingDepth;
      this->StartValue = this->PendingValue;
      this->Tau[0] = tQ - this->PendingDepth;
      this->Upsilon[0] = vQ - this->PendingValue;
      this->Merged = 1;
      this->PieceDeviation = deviation;
      this->MergedSensitivity = sensitivity;
    }
    this->PendingDepth = tQ;
    this->PendingValue = vQ;
  }

  void FlushPending()
  {
    this->W.Put(this->PendingDepth, this->PendingValue, this->Merged > 0);
    this->Merged = 0;
  }

  AdaptiveTolerances Tol;
  double StartDepth = 0.0;
  double StartValue = 0.0;
  double PendingDepth = 0.0;
  double PendingValue = 0.0;
  // The value range of [S, P], and whether it is not monotone (paper
  // criterion: merged through an extremum inside a transparent range).
  double Lo = 0.0;
  double Hi = 0.0;
  bool Mixed = false;
  bool PendingForced = false;
  int Merged = 0;
  int Direction = 0;
  // Error criterion: the ends of the pieces merged into [S, P] (the last is
  // P) relative to S, the largest departure of a piece from its own chord,
  // and the largest sensitivity of the pieces.
  double Tau[kMaxMergedPoints];
  double Upsilon[kMaxMergedPoints];
  double PieceDeviation = 0.0;
  double MergedSensitivity = 0.0;
  double PatchSensitivity = 0.0;
  int MaxMerge = kMaxMergedPoints;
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

/// The uniform sampler: samples at every t = k * step of a run, either by a
/// walk over the cells (where they may be empty) or from sample to sample.
class UniformBuilder : public RunBuilder
{
public:
  UniformBuilder(SampleList& out, double step)
    : RunBuilder(out)
    , Step(step)
  {
  }

  /// A new run from tEnter: its first sample after the entry is the first
  /// multiple of the step beyond tEnter. The multiples then carry on from
  /// piece to piece of the run (a multiple on a patch face is sampled once).
  void Begin(double tEnter)
  {
    this->BeginRun();
    this->Active = this->Resolves(tEnter);
    if (this->Active)
    {
      this->K = FirstMultipleAbove(tEnter, this->Step);
      this->TK = this->K * this->Step;
    }
    else
    {
      this->TK = kInf;
    }
  }
  /// A new run from the sample (t0, v0) before the patch it opens in (in a
  /// skipped patch): its next samples are the multiples beyond t0, which
  /// must itself be a multiple.
  void BeginAt(double t0, double v0)
  {
    this->BeginRun();
    this->Active = this->Resolves(t0);
    this->K = FirstMultipleAbove(t0, this->Step);
    this->TK = this->K * this->Step;
    this->W.Put(t0, v0);
    this->State = Valid;
  }
  /// The last multiple of the step at or before t, in t0; false where the
  /// step cannot resolve consecutive multiples (FirstMultipleAbove would
  /// not end there).
  bool MultipleAtOrBefore(double t, double& t0) const
  {
    if (!this->Resolves(t))
    {
      return false;
    }
    t0 = (FirstMultipleAbove(t, this->Step) - 1.0) * this->Step;
    return true;
  }
  /// The multiple the run would sample next (+inf when inactive).
  double NextMultiple() const { return this->Active ? this->TK : kInf; }
  /// Whether the run ends on a valid stretch (not in a gap).
  bool EndsValid() const { return this->State == Valid; }
  /// Ends the run at (t, v) beyond its last piece's exit, instead of the
  /// exit (in the skipped patch after it).
  void FinishAt(double t, double v)
  {
    this->W.Put(t, v);
    this->State = None;
    this->W.Flush();
  }
  /// The next piece [tEnter, tExit] of the run. Past depths at which the
  /// step cannot resolve consecutive multiples (|t| / step >= 2^52), entry
  /// and exit only.
  void Piece(const RayAxes& r, double tEnter, double tExit)
  {
    this->Dir = r.Direction;
    this->TExit = tExit;
    if (!(this->Resolves(tEnter) && this->Resolves(tExit)))
    {
      this->Active = false;
      this->TK = kInf;
    }
  }

  /// The cell walk's visitor.
  void operator()(
    double ta, double tb, const CellValues& v, bool valid, const Point3& p0, const Point3& dp)
  {
    if (!valid)
    {
      if (this->State == Valid)
      {
        this->W.Put(ta, this->VEnd);
      }
      this->EnterGap(ta);
      if (this->Active && this->TK <= tb)
      {
        this->K = FirstMultipleAbove(tb, this->Step);
        this->TK = this->K * this->Step;
      }
      return;
    }
    if (this->State != Valid)
    {
      this->ResumeAt(ta, Trilinear(v, p0[0], p0[1], p0[2]));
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

  /// From sample to sample over the piece [tEnter, tExit] of a box whose
  /// values are all finite: each sample interpolated in its own cell, the
  /// cells in between not visited.
  template <typename T>
  void Direct(const PatchView<T>& volume, const PatchBox& box, const RayAxes& r, double tEnter)
  {
    auto at = [&](double t)
    {
      const double p[3] = { r.Origin[0] + t * r.Direction[0], r.Origin[1] + t * r.Direction[1],
        r.Origin[2] + t * r.Direction[2] };
      return FieldAt(volume, box, p);
    };
    if (this->State != Valid)
    {
      this->ResumeAt(tEnter, at(tEnter));
    }
    while (this->TK < this->TExit)
    {
      this->W.Put(this->TK, at(this->TK));
      this->K += 1.0;
      this->TK = this->K * this->Step;
    }
    this->VEnd = at(this->TExit);
  }

  /// Ends the run at the exit of its last piece.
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
    this->State = None;
    this->W.Flush();
  }

  void Flush() { this->W.Flush(); }

private:
  bool Resolves(double t) const
  {
    // Beyond 2^52 multiples, k + 1 and k would round to the same depth.
    const double lim = 4503599627370496.0;
    return this->Step > 0.0 && std::isfinite(this->Step) && std::fabs(t) / this->Step < lim;
  }

  double Step;
  Point3 Dir{};
  double TExit = 0.0;
  bool Active = false;
  double K = 0.0;
  double TK = kInf;
  double VEnd = 0.0;
};

/// The patch `patch` as a box of itself.
template <typename T>
PatchBox WholeBox(const PatchView<T>& patch)
{
  return PatchBox{ { 0, 0, 0 }, patch.cells };
}

/// Clips the ray to the patch box [0, cells]^3 and to [tMin, tMax]; false
/// (the ray misses) also for an empty patch, a zero direction, a
/// zero-length overlap (e.g. touching only a corner) and any NaN input.
template <typename T>
bool ClipToPatch(const PatchView<T>& patch, const IndexRay& ray, double tMin, double tMax,
  RayAxes& axes, double& tEnter, double& tExit)
{
  for (int a = 0; a < 3; ++a)
  {
    if (patch.cells[a] <= 0)
    {
      return false;
    }
  }
  if (!PrepareRay(ray, axes))
  {
    return false;
  }
  tEnter = tMin;
  tExit = tMax;
  return ClipToBox(axes, { 0.0, 0.0, 0.0 },
    { double(patch.cells[0]), double(patch.cells[1]), double(patch.cells[2]) }, tEnter, tExit);
}

} // namespace

template <typename T>
void SampleAdaptive(const PatchView<T>& patch, const IndexRay& ray, double tMin, double tMax,
  const AdaptiveTolerances& tol, SampleList& out)
{
  RayAxes r;
  double tEnter, tExit;
  if (!ClipToPatch(patch, ray, tMin, tMax, r, tEnter, tExit))
  {
    return;
  }
  auto sample = [&](auto& b)
  {
    b.Begin();
    WalkCells(patch, WholeBox(patch), r, tEnter, tExit, b);
    b.Finish(tExit);
  };
  if (tol.Criterion == MergeCriterion::ErrorBound && tol.TransferFunction)
  {
    // Without the patch's statistics, the sensitivity of every value the
    // transfer function spans bounds that of the patch's.
    AdaptiveBuilder<true> b(out, tol);
    const TransferFunctionTable& tf = *tol.TransferFunction;
    b.SetPatchSensitivity(tf.Sensitivity(tf.GetScalarMin(), tf.GetScalarMax()));
    sample(b);
  }
  else
  {
    AdaptiveBuilder<false> b(out, tol);
    sample(b);
  }
}

template <typename T>
void SampleUniform(const PatchView<T>& patch, const IndexRay& ray, double tMin, double tMax,
  double step, SampleList& out)
{
  RayAxes r;
  double tEnter, tExit;
  if (!ClipToPatch(patch, ray, tMin, tMax, r, tEnter, tExit))
  {
    return;
  }
  UniformBuilder b(out, step);
  b.Begin(tEnter);
  b.Piece(r, tEnter, tExit);
  WalkCells(patch, WholeBox(patch), r, tEnter, tExit, b);
  b.Finish();
}

/// Error criterion: into how many equal steps the ray's piece [tEnter,
/// tExit] of a patch without non-finite values can be cut, each composited
/// as the chord between its ends, within the error bound and the depth
/// tolerance; 0 when the cell walk would visit no more cells than that.
/// A step departs from its chord by at most twice the patch's linear
/// residual (wherever it lies in the patch), or by PatchChordBound, which
/// falls with the step and so fixes the number of steps when the first
/// does not pass.
inline int PatchSteps(const PatchStatistics& stats, const PatchChordBound& bound, double tEnter,
  double tExit, double sensitivity, const AdaptiveTolerances& tol, const RayAxes& r)
{
  const double len = tExit - tEnter;
  // About the number of cells the walk visits: the faces it crosses, plus one.
  const double cells =
    1.0 + len * (std::fabs(r.Direction[0]) + std::fabs(r.Direction[1]) + std::fabs(r.Direction[2]));
  const double limit = std::min(cells, static_cast<double>(kMaxPatchSteps));
  double steps = std::max(1.0, std::ceil(len / tol.Depth));
  if (!(2.0 * stats.LinearResidual * sensitivity <= tol.Error))
  {
    const double needed = bound.Steps(len, tol.Error / sensitivity);
    steps = needed > steps ? needed : steps;
    steps = needed == needed ? steps : kInf; // NaN (0 / 0): walk
  }
  return steps <= limit ? static_cast<int>(steps) : 0;
}

//------------------------------------------------------------------------------

inline RaySettings WithTolerancesInRange(RaySettings settings)
{
  settings.Tolerances = InRange(settings.Tolerances);
  return settings;
}

template <typename T>
struct RaySampler<T>::Internals
{
  Internals(const PatchView<T>& volume, const PatchGrid& patches, const RaySettings& settings,
    SampleList& out)
    : Volume(volume)
    , Patches(patches)
    , Settings(WithTolerancesInRange(settings))
    , Paper(out, settings.Tolerances)
    , Error(out, settings.Tolerances)
    , Uniform(out, settings.Step)
    , ErrorMode(settings.Sampling == SamplingMethod::Adaptive &&
        settings.Tolerances.Criterion == MergeCriterion::ErrorBound &&
        settings.Tolerances.TransferFunction)
  {
  }

  PatchView<T> Volume;
  const PatchGrid& Patches;
  RaySettings Settings;
  AdaptiveBuilder<false> Paper;
  AdaptiveBuilder<true> Error;
  UniformBuilder Uniform;
  bool ErrorMode;
  RayAxes Ray{};
  bool InRun = false;
  double RunExit = 0.0;
  SamplerCounters Counters;
};

template <typename T>
RaySampler<T>::RaySampler(const PatchView<T>& volume, const PatchGrid& patches,
  const RaySettings& settings, SampleList& out)
  : Impl(new Internals(volume, patches, settings, out))
{
}

template <typename T>
RaySampler<T>::~RaySampler() = default;

template <typename T>
void RaySampler<T>::BeginRay(const RayAxes& ray)
{
  this->Impl->Ray = ray;
  this->Impl->InRun = false;
}

template <typename T>
bool RaySampler<T>::InRun() const
{
  return this->Impl->InRun;
}

template <typename T>
const SamplerCounters& RaySampler<T>::GetCounters() const
{
  return this->Impl->Counters;
}

template <typename T>
void RaySampler<T>::SamplePatch(std::size_t index, const PatchBox& box, double tEnter, double tExit,
  const SkippedNeighbour& before)
{
  Internals& s = *this->Impl;
  const PatchStatistics& stats = s.Patches.GetStatistics(index);
  ++s.Counters.Patches;
  if (!s.InRun)
  {
    if (s.Settings.Sampling == SamplingMethod::Uniform)
    {
      // The last multiple at or before the entry, in the skipped patch.
      double t0 = 0.0;
      if (before.Valid && s.Uniform.MultipleAtOrBefore(tEnter, t0) && t0 >= before.TEnter &&
        t0 < tEnter)
      {
        const RayAxes& r = s.Ray;
        const double p[3] = { r.Origin[0] + t0 * r.Direction[0], r.Origin[1] + t0 * r.Direction[1],
          r.Origin[2] + t0 * r.Direction[2] };
        s.Uniform.BeginAt(t0, FieldAt(s.Volume, before.Box, p));
      }
      else
      {
        s.Uniform.Begin(tEnter);
      }
    }
    else if (s.ErrorMode)
    {
      s.Error.Begin();
    }
    else
    {
      s.Paper.Begin();
    }
  }
  s.InRun = true;
  s.RunExit = tExit;
  // A patch with no finite value has the empty range: no sensitivity.
  const double sensitivity = s.ErrorMode && stats.Minimum <= stats.Maximum
    ? s.Settings.Tolerances.TransferFunction->Sensitivity(stats.Minimum, stats.Maximum)
    : 0.0;
  if (s.ErrorMode)
  {
    s.Error.SetPatchSensitivity(sensitivity);
  }
  if (s.ErrorMode && !stats.NonFinite)
  {
    const PatchChordBound bound(stats, s.Ray.Direction);
    const int steps =
      PatchSteps(stats, bound, tEnter, tExit, sensitivity, s.Settings.Tolerances, s.Ray);
    if (steps > 0)
    {
      // Fewer steps than the cells a walk would visit: cross the patch
      // from sample to sample, its cells not visited.
      const RayAxes& r = s.Ray;
      auto at = [&](double t)
      {
        const double p[3] = { r.Origin[0] + t * r.Direction[0], r.Origin[1] + t * r.Direction[1],
          r.Origin[2] + t * r.Direction[2] };
        return FieldAt(s.Volume, box, p);
      };
      const double h = (tExit - tEnter) / steps;
      const double deviation = std::min(2.0 * stats.LinearResidual, bound(h));
      s.Error.SteppedPatch(tEnter, tExit, steps, at, deviation, sensitivity);
      s.Error.Flush();
      ++(steps == 1 ? s.Counters.LinearPatches : s.Counters.SteppedPatches);
      return;
    }
  }
  const RayAxes& r = s.Ray;
  if (s.Settings.Sampling == SamplingMethod::Uniform)
  {
    s.Uniform.Piece(r, tEnter, tExit);
    if (stats.NonFinite)
    {
      s.Counters.Cells += WalkCells(s.Volume, box, r, tEnter, tExit, s.Uniform);
    }
    else
    {
      s.Uniform.Direct(s.Volume, box, r, tEnter);
    }
    s.Uniform.Flush();
  }
  else
  {
    auto walk = [&](auto& builder)
    {
      s.Counters.Cells += stats.NonFinite
        ? WalkCells<true>(s.Volume, box, r, tEnter, tExit, builder)
        : WalkCells<false>(s.Volume, box, r, tEnter, tExit, builder);
      builder.Flush();
    };
    if (s.ErrorMode)
    {
      walk(s.Error);
    }
    else
    {
      walk(s.Paper);
    }
  }
}

template <typename T>
void RaySampler<T>::EndRun(const SkippedNeighbour& after)
{
  Internals& s = *this->Impl;
  if (!s.InRun)
  {
    return;
  }
  if (s.Settings.Sampling == SamplingMethod::Uniform)
  {
    // The first multiple at or after the exit, in the skipped patch.
    const double t1 = s.Uniform.NextMultiple();
    if (after.Valid && s.Uniform.EndsValid() && t1 > after.TEnter && t1 <= after.TExit)
    {
      const RayAxes& r = s.Ray;
      const double p[3] = { r.Origin[0] + t1 * r.Direction[0], r.Origin[1] + t1 * r.Direction[1],
        r.Origin[2] + t1 * r.Direction[2] };
      s.Uniform.FinishAt(t1, FieldAt(s.Volume, after.Box, p));
    }
    else
    {
      s.Uniform.Finish();
    }
  }
  else if (s.ErrorMode)
  {
    s.Error.Finish(s.RunExit);
  }
  else
  {
    s.Paper.Finish(s.RunExit);
  }
  s.InRun = false;
}

// The explicit instantiations announced by the extern declarations in the
// header, for every scalar type a VTK data array can hold.
#define apv_PatchSampler_INSTANTIATE(T)                                                            \
  template void SampleAdaptive<T>(                                                                 \
    const PatchView<T>&, const IndexRay&, double, double, const AdaptiveTolerances&, SampleList&); \
  template void SampleUniform<T>(                                                                  \
    const PatchView<T>&, const IndexRay&, double, double, double, SampleList&);                    \
  template class RaySampler<T>
apv_PatchSampler_INSTANTIATE(char);
apv_PatchSampler_INSTANTIATE(signed char);
apv_PatchSampler_INSTANTIATE(unsigned char);
apv_PatchSampler_INSTANTIATE(short);
apv_PatchSampler_INSTANTIATE(unsigned short);
apv_PatchSampler_INSTANTIATE(int);
apv_PatchSampler_INSTANTIATE(unsigned int);
apv_PatchSampler_INSTANTIATE(long);
apv_PatchSampler_INSTANTIATE(unsigned long);
apv_PatchSampler_INSTANTIATE(long long);
apv_PatchSampler_INSTANTIATE(unsigned long long);
apv_PatchSampler_INSTANTIATE(float);
apv_PatchSampler_INSTANTIATE(double);
#undef apv_PatchSampler_INSTANTIATE

} // namespace apv
