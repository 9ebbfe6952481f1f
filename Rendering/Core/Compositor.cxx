// SPDX-License-Identifier: BSD-3-Clause
#include "Compositor.h"

#include "FastMath.h"
#include "Float4.h"
#include "LookupWeights.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace apv
{

namespace
{

void CheckThreshold(double threshold)
{
  if (!(threshold > 0.0)) // also NaN
  {
    throw std::invalid_argument("Compositor: TerminationOpacity must be > 0");
  }
}

// Lights a segment of premultiplied colour rgb and opacity alpha whose ends
// have the shades f and b, w being the back end's weight (Compositor::
// Composite with a shader). Returns false when gradient opacity left it
// transparent.
inline bool ShadeSegment(
  const SampleShade& f, const SampleShade& b, double w, double rgb[3], double& alpha)
{
  const double opacityFactor = 0.5 * (double(f.Opacity) + double(b.Opacity));
  if (opacityFactor != 1.0)
  {
    if (!(opacityFactor > 0.0))
    {
      return false;
    }
    // The factor scales the optical depth; an opaque segment stays opaque.
    const double scaled = alpha >= 1.0 ? 1.0 : -std::expm1(opacityFactor * std::log1p(-alpha));
    const double k = scaled / alpha;
    rgb[0] *= k;
    rgb[1] *= k;
    rgb[2] *= k;
    alpha = scaled;
    if (!(alpha > 0.0))
    {
      return false;
    }
  }
  const double v = 1.0 - w;
  for (int c = 0; c < 3; ++c)
  {
    rgb[c] = rgb[c] * (v * f.Diffuse[c] + w * b.Diffuse[c]) +
      alpha * (v * f.Specular[c] + w * b.Specular[c]);
  }
  return true;
}

// The shade of a stream's samples, each asked for once: the front's is
// kept while consecutive segments have some opacity. Empty when unshaded.
template <bool Shaded>
struct ShadeCache
{
  ShadeCache(RayShader*, const RayAccumulator&, bool) {}
  void Skip() {}
  bool Apply(double, double, double, double*, double&) { return true; }
  void Store(RayAccumulator&) const {}
};

template <>
struct ShadeCache<true>
{
  RayShader* Shader;
  bool FrontKnown;
  SampleShade Front;

  ShadeCache(RayShader* shader, const RayAccumulator& acc, bool joined)
    : Shader(shader)
    , FrontKnown(joined && acc.FrontShaded)
    , Front(acc.FrontShade)
  {
  }
  // The segment's back sample becomes the next front, unshaded.
  void Skip() { this->FrontKnown = false; }
  // Shades the segment [frontDepth, backDepth]; false: transparent now.
  bool Apply(double frontDepth, double backDepth, double w, double* rgb, double& alpha)
  {
    if (!this->FrontKnown)
    {
      this->Front = this->Shader->Shade(frontDepth);
    }
    const SampleShade back = this->Shader->Shade(backDepth);
    const bool visible = ShadeSegment(this->Front, back, w, rgb, alpha);
    this->Front = back;
    this->FrontKnown = true;
    return visible;
  }
  void Store(RayAccumulator& acc) const
  {
    acc.FrontShaded = this->FrontKnown;
    acc.FrontShade = this->Front;
  }
};

// The loop shared by both methods; `classify` gives a segment's
// premultiplied RGBA. Inlined per method, so the per-segment call is free.
// Stream: the first segment starts at acc.Front (when set), and the last
// sample becomes the new front.
template <bool Stream, bool Shaded, typename Classify>
bool CompositeSegments(const Sample* samples, std::size_t count, RayAccumulator& acc,
  double threshold, RayShader* shader, bool postClassification, const Classify& classify)
{
  if (acc.Terminated)
  {
    return true;
  }
  if (count == 0)
  {
    return false;
  }
  std::array<double, 4> c = acc.RGBA;
  double firstHit = acc.FirstHitDepth;
  std::size_t used = count;
  bool terminated = false;
  const bool joined = Stream && acc.HasFront;
  Sample front = joined ? acc.Front : samples[0];
  ShadeCache<Shaded> shades(shader, acc, joined);
  // Each sample's value is tested once, as the back of one segment, and
  // carried over as the front of the next.
  bool frontFinite = std::isfinite(front.value);
  for (std::size_t k = joined ? 0 : 1; k < count; ++k)
  {
    const Sample& back = samples[k];
    const double length = back.depth - front.depth;
    const bool backFinite = std::isfinite(back.value);
    // Non-finite depths give a non-finite or NaN length.
    const bool segment = frontFinite & backFinite & (length > 0.0) & std::isfinite(length);
    frontFinite = backFinite;
    const double frontDepth = front.depth;
    const double frontValue = front.value;
    front = back;
    if (!segment)
    {
      shades.Skip();
      continue;
    }
    double s[4];
    classify(frontValue, back.value, length, s);
    if (!(s[3] > 0.0))
    {
      shades.Skip();
      continue;
    }
    if (Shaded &&
      !shades.Apply(
        frontDepth, back.depth, postClassification ? 0.0 : BackShadeWeight(s[3]), s, s[3]))
    {
      continue;
    }
    if (firstHit == std::numeric_limits<double>::infinity())
    {
      firstHit = frontDepth;
    }
    const double t = 1.0 - c[3];
    c[0] += t * s[0];
    c[1] += t * s[1];
    c[2] += t * s[2];
    c[3] += t * s[3];
    if (c[3] >= threshold)
    {
      terminated = true;
      used = k + 1;
      break;
    }
  }
  acc.RGBA = c;
  acc.FirstHitDepth = firstHit;
  acc.SamplesUsed += used;
  acc.Terminated = terminated;
  if (Stream)
  {
    acc.Front = samples[count - 1];
    acc.HasFront = true;
    shades.Store(acc);
  }
  return terminated;
}

using IndexPoint = TransferFunctionTable::IndexPoint;

// The improved depth mode with the fractional index, the default and the
// hot path: the same segment integral as PreintegrationTable::
// LookupPrepared (exact opacity from the mean extinction, chroma bilinear in
// front index and index difference between two depth slices), written as
// one loop so that nothing in it is a call: each sample prepared once, the
// depth blend kept while the length repeats, and segments of the fixed
// length (uniform sampling) looked up in one pre-blended slice.
template <bool Stream, bool Shaded>
bool CompositeFractional(const PreintegrationTable& table, const float* fixedSlice,
  double fixedLength, const Sample* samples, std::size_t count, RayAccumulator& acc,
  double threshold, RayShader* shader)
{
  if (acc.Terminated)
  {
    return true;
  }
  if (count == 0)
  {
    return false;
  }
  const TransferFunctionTable::IndexView iv = table.GetTransferFunction().GetIndexView();
  const PreintegrationTable::ChromaView cv = table.GetChromaView();
  const double fixedTolerance = 1e-9 * fixedLength;
  const int n = cv.N;

  double c[4] = { acc.RGBA[0], acc.RGBA[1], acc.RGBA[2], acc.RGBA[3] };
  double firstHit = acc.FirstHitDepth;
  std::size_t used = count;
  bool terminated = false;
  const bool joined = Stream && acc.HasFront;
  Sample front = joined ? acc.Front : samples[0];
  ShadeCache<Shaded> shades(shader, acc, joined);
  bool frontFinite = std::isfinite(front.value);
  IndexPoint pf = iv.Prepare(front.value);

  double blendLength = -1.0;
  const float* slice0 = nullptr;
  const float* slice1 = nullptr;
  float w0 = 1.0f, w1 = 0.0f;

  for (std::size_t k = joined ? 0 : 1; k < count; ++k)
  {
    const Sample back = samples[k];
    const double length = back.depth - front.depth;
    const bool backFinite = std::isfinite(back.value);
    const IndexPoint pb = iv.Prepare(back.value);
    const double frontDepth = front.depth;
    const IndexPoint p0 = pf;
    const bool segment = frontFinite & backFinite & (length > 0.0) & std::isfinite(length);
    front = back;
    pf = pb;
    frontFinite = backFinite;
    if (!segment)
    {
      shades.Skip();
      continue;
    }
    // The exact mean extinction of the ramp.
    const double tauBar = iv.MeanExtinction(p0, pb);
    if (!(tauBar > 0.0))
    {
      shades.Skip();
      continue;
    }
    const double opticalDepth = length * tauBar;
    double alpha = OpacityOf(opticalDepth);

    // The four entries and their weights.
    const BilinearEntries w = LookupEntries(n, p0.X, pb.X);
    const std::size_t e0 = w.Entry[0], e1 = w.Entry[1], e2 = w.Entry[2], e3 = w.Entry[3];
    const Float4 q0 = Splat4(w.W[0]);
    const Float4 q1 = Splat4(w.W[1]);
    const Float4 q2 = Splat4(w.W[2]);
    const Float4 q3 = Splat4(w.W[3]);
    Float4 sum;
    if (fixedSlice && std::fabs(length - fixedLength) <= fixedTolerance)
    {
      sum = q0 * Load4(fixedSlice + 4 * e0) + q1 * Load4(fixedSlice + 4 * e1) +
        q2 * Load4(fixedSlice + 4 * e2) + q3 * Load4(fixedSlice + 4 * e3);
    }
    else
    {
      if (length != blendLength)
      {
        const DepthQuantizer::Blend b =
          cv.Quantizer->InterpolateFast(length * cv.InvNormalisationLength);
        slice0 = table.GetChromaSlice(b.Slice0);
        slice1 = table.GetChromaSlice(b.Slice1);
        w1 = static_cast<float>(b.Weight1);
        w0 = 1.0f - w1;
        blendLength = length;
      }
      const std::size_t s = cv.EntryStride;
      const Float4 a = q0 * Load4(slice0 + s * e0) + q1 * Load4(slice0 + s * e1) +
        q2 * Load4(slice0 + s * e2) + q3 * Load4(slice0 + s * e3);
      const Float4 b = q0 * Load4(slice1 + s * e0) + q1 * Load4(slice1 + s * e1) +
        q2 * Load4(slice1 + s * e2) + q3 * Load4(slice1 + s * e3);
      sum = Splat4(w0) * a + Splat4(w1) * b;
    }
    // Chroma weight 0: all the interpolated entries are transparent.
    const double scale = sum[3] > 0.0f ? alpha / sum[3] : 0.0;
    double rgb[3] = { scale * sum[0], scale * sum[1], scale * sum[2] };
    if (Shaded &&
      !shades.Apply(frontDepth, back.depth, BackShadeWeightOf(opticalDepth, alpha), rgb, alpha))
    {
      continue;
    }
    if (firstHit == std::numeric_limits<double>::infinity())
    {
      firstHit = frontDepth;
    }
    const double t = 1.0 - c[3];
    c[0] += t * rgb[0];
    c[1] += t * rgb[1];
    c[2] += t * rgb[2];
    c[3] += t * alpha;
    if (c[3] >= threshold)
    {
      terminated = true;
      used = k + 1;
      break;
    }
  }
  acc.RGBA = { c[0], c[1], c[2], c[3] };
  acc.FirstHitDepth = firstHit;
  acc.SamplesUsed += used;
  acc.Terminated = terminated;
  if (Stream)
  {
    acc.Front = samples[count - 1];
    acc.HasFront = true;
    shades.Store(acc);
  }
  return terminated;
}

} // namespace

void CompositeBehind(RayAccumulator& front, const RayAccumulator& back)
{
  if (front.Terminated)
  {
    return;
  }
  const double t = 1.0 - front.RGBA[3];
  for (int c = 0; c < 4; ++c)
  {
    front.RGBA[c] += t * back.RGBA[c];
  }
  if (front.FirstHitDepth == std::numeric_limits<double>::infinity())
  {
    front.FirstHitDepth = back.FirstHitDepth;
  }
  front.SamplesUsed += back.SamplesUsed;
  // The back fragment reached the threshold on its own, so the sum has too.
  front.Terminated = back.Terminated;
}

Compositor::Compositor(const PreintegrationTable& table, const CompositorSettings& settings)
  : Method(CompositingMethod::Preintegrated)
  , Settings(settings)
  , Table(&table)
{
  if (!table.IsBuilt())
  {
    throw std::invalid_argument("Compositor: the preintegration table is not built");
  }
  CheckThreshold(settings.TerminationOpacity);
  const PreintegrationSettings& t = table.GetSettings();
  if (settings.FixedLength > 0.0 && std::isfinite(settings.FixedLength) &&
    t.Quantizer.GetMode() == DepthQuantizerMode::Improved && t.FractionalIndex)
  {
    this->FixedLengthSlice = table.BlendedSlice(settings.FixedLength);
  }
}

Compositor::Compositor(const TransferFunctionTable& tf, const CompositorSettings& settings)
  : Method(CompositingMethod::PostClassification)
  , Settings(settings)
  , TF(&tf)
{
  if (tf.Size() < 2)
  {
    throw std::invalid_argument("Compositor: empty transfer function");
  }
  CheckThreshold(settings.TerminationOpacity);
}

bool Compositor::Composite(
  const Sample* samples, std::size_t count, RayAccumulator& acc, RayShader* shader) const
{
  return shader ? this->Run<false, true>(samples, count, acc, shader)
                : this->Run<false, false>(samples, count, acc, nullptr);
}

bool Compositor::CompositeStream(
  const Sample* samples, std::size_t count, RayAccumulator& acc, RayShader* shader) const
{
  return shader ? this->Run<true, true>(samples, count, acc, shader)
                : this->Run<true, false>(samples, count, acc, nullptr);
}

template <bool Stream, bool Shaded>
bool Compositor::Run(
  const Sample* samples, std::size_t count, RayAccumulator& acc, RayShader* shader) const
{
  const double threshold = this->Settings.TerminationOpacity;
  if (this->Method == CompositingMethod::Preintegrated)
  {
    const PreintegrationTable& table = *this->Table;
    const PreintegrationSettings& settings = table.GetSettings();
    if (settings.Quantizer.GetMode() == DepthQuantizerMode::Improved && settings.FractionalIndex)
    {
      return CompositeFractional<Stream, Shaded>(table,
        this->FixedLengthSlice.empty() ? nullptr : this->FixedLengthSlice.data(),
        this->Settings.FixedLength, samples, count, acc, threshold, shader);
    }
    return CompositeSegments<Stream, Shaded>(samples, count, acc, threshold, shader, false,
      [&table](double front, double back, double length, double* out)
      {
        const RGBA e = table.Lookup(front, back, length);
        out[0] = e[0];
        out[1] = e[1];
        out[2] = e[2];
        out[3] = e[3];
      });
  }
  const TransferFunctionTable& tf = *this->TF;
  const double invUnit = 1.0 / tf.GetUnitDistance();
  return CompositeSegments<Stream, Shaded>(samples, count, acc, threshold, shader, true,
    [&tf, invUnit](double front, double, double length, double* out)
    {
      const double x = tf.FractionalIndex(front);
      // log1p(-1) = -inf gives alpha = 1 for an opaque entry; length > 0 here.
      const double alpha = -std::expm1(length * invUnit * std::log1p(-tf.OpacityAt(x)));
      const std::array<double, 3> color = tf.ColorAt(x);
      out[0] = color[0] * alpha;
      out[1] = color[1] * alpha;
      out[2] = color[2] * alpha;
      out[3] = alpha;
    });
}

} // namespace apv
