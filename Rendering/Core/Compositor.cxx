// SPDX-License-Identifier: BSD-3-Clause
#include "Compositor.h"

#include <cmath>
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

// The loop shared by both methods; `classify` gives a segment's
// premultiplied RGBA. Inlined per method, so the per-segment call is free.
// Stream: the first segment starts at acc.Front (when set), and the last
// sample becomes the new front.
template <bool Stream, typename Classify>
bool CompositeSegments(const Sample* samples, std::size_t count, RayAccumulator& acc,
  double threshold, const Classify& classify)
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
      continue;
    }
    double s[4];
    classify(frontValue, back.value, length, s);
    if (!(s[3] > 0.0))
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

bool Compositor::Composite(const Sample* samples, std::size_t count, RayAccumulator& acc) const
{
  return this->Run<false>(samples, count, acc);
}

bool Compositor::CompositeStream(
  const Sample* samples, std::size_t count, RayAccumulator& acc) const
{
  return this->Run<true>(samples, count, acc);
}

template <bool Stream>
bool Compositor::Run(const Sample* samples, std::size_t count, RayAccumulator& acc) const
{
  const double threshold = this->Settings.TerminationOpacity;
  if (this->Method == CompositingMethod::Preintegrated)
  {
    const PreintegrationTable& table = *this->Table;
    const PreintegrationSettings& settings = table.GetSettings();
    if (settings.Quantizer.GetMode() == DepthQuantizerMode::Improved && settings.FractionalIndex)
    {
      // Segments come in order: the back sample of one is the front of the
      // next, so each sample is prepared once (kept by its value; NaN never
      // gets here), and the depth blend is kept while the length repeats.
      const TransferFunctionTable& tf = table.GetTransferFunction();
      TransferFunctionTable::IndexPoint kept{}; // read only once keptValue is set
      double keptValue = std::numeric_limits<double>::quiet_NaN();
      PreintegrationTable::DepthBlendCache blend;
      return CompositeSegments<Stream>(samples, count, acc, threshold,
        [&](double front, double back, double length, double* out)
        {
          const TransferFunctionTable::IndexPoint f = front == keptValue ? kept : tf.Prepare(front);
          kept = tf.Prepare(back);
          keptValue = back;
          const RGBA e = table.LookupPrepared(f, kept, length, blend);
          out[0] = e[0];
          out[1] = e[1];
          out[2] = e[2];
          out[3] = e[3];
        });
    }
    return CompositeSegments<Stream>(samples, count, acc, threshold,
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
  return CompositeSegments<Stream>(samples, count, acc, threshold,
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
