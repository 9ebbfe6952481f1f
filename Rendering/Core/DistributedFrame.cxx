// SPDX-License-Identifier: BSD-3-Clause
#include "DistributedFrame.h"

#include "RayCaster.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <ctime>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

namespace apv
{

namespace
{
/// CPU seconds of the calling thread: the work a sampling item did,
/// whatever share of a core the process got (several processes on one
/// node time-share it). 0 where the clock is missing.
double ThreadCPUSeconds()
{
#if defined(CLOCK_THREAD_CPUTIME_ID)
  timespec t{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t) == 0)
  {
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
  }
#endif
  return 0.0;
}
} // namespace

namespace
{

// The two records a rank sends, in the host's byte layout. Both are a
// multiple of 8 bytes long, so records stay aligned in a message.
struct PackageHeader
{
  std::uint32_t Pixel; ///< y * width + x
  std::uint32_t Count; ///< samples that follow
};
static_assert(sizeof(PackageHeader) == 8, "packed header");
static_assert(sizeof(Sample) == 16, "two doubles");

struct FragmentRecord
{
  std::uint32_t Pixel;
  std::uint32_t Samples; ///< placed for the package (for the sample counts)
  double EntryDepth;
  double FirstHitDepth;
  float RGBA[4];
};
static_assert(sizeof(FragmentRecord) == 40, "packed fragment");

// A tile's pixels on their way to the root: the tile's number, then per
// pixel (row by row) its RGBA, depth and sample count.
struct PixelRecord
{
  float RGBA[4];
  float Depth;
  std::uint32_t Samples;
};
static_assert(sizeof(PixelRecord) == 24, "packed pixel");

template <typename Record>
void Append(std::vector<std::uint8_t>& bytes, const Record& record)
{
  const std::size_t at = bytes.size();
  bytes.resize(at + sizeof(Record));
  std::memcpy(bytes.data() + at, &record, sizeof(Record));
}

// Reads records from a message, refusing to read past its end: a short or
// corrupt message is an error, not a crash.
class Reader
{
public:
  explicit Reader(const std::vector<std::uint8_t>& bytes)
    : Data(bytes.data())
    , Size(bytes.size())
  {
  }
  bool AtEnd() const { return this->Offset == this->Size; }
  template <typename Record>
  Record Read()
  {
    Record r;
    this->Check(sizeof(Record));
    std::memcpy(&r, this->Data + this->Offset, sizeof(Record));
    this->Offset += sizeof(Record);
    return r;
  }
  /// The next `bytes` bytes, skipped.
  const std::uint8_t* Skip(std::size_t bytes)
  {
    this->Check(bytes);
    const std::uint8_t* at = this->Data + this->Offset;
    this->Offset += bytes;
    return at;
  }

private:
  void Check(std::size_t bytes) const
  {
    if (bytes > this->Size - this->Offset)
    {
      throw std::runtime_error("distributed frame: a message ends inside a record (" +
        std::to_string(this->Size) + " bytes)");
    }
  }
  const std::uint8_t* Data;
  std::size_t Size;
  std::size_t Offset = 0;
};

PixelRect Intersect(const PixelRect& a, const PixelRect& b)
{
  return { std::max(a.X0, b.X0), std::max(a.Y0, b.Y0), std::min(a.X1, b.X1), std::min(a.Y1, b.Y1) };
}

double Seconds(std::chrono::steady_clock::time_point from)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - from).count();
}

} // namespace

//------------------------------------------------------------------------------
void FrameImage::Reset(int width, int height)
{
  this->Width = std::max(0, width);
  this->Height = std::max(0, height);
  const std::size_t pixels = std::size_t(this->Width) * std::size_t(this->Height);
  this->RGBA.assign(4 * pixels, 0.0f);
  this->Depth.assign(pixels, std::numeric_limits<float>::infinity());
  this->SampleCount.assign(pixels, 0);
}

//------------------------------------------------------------------------------
DistributedFrame::DistributedFrame(const CameraRays& rays, const PixelRect& area, int tileSize,
  const RaySettings& settings, const Compositor& compositor, PackageMode mode, ParallelFor parallel)
  : Rays(rays)
  , Tiles(Intersect(area, { 0, 0, rays.GetWidth(), rays.GetHeight() }), tileSize)
  , Settings(settings)
  , Composite(&compositor)
  , Mode(mode)
  , Parallel(parallel ? std::move(parallel) : ParallelFor(SerialFor))
{
  if (std::size_t(rays.GetWidth()) * std::size_t(rays.GetHeight()) >
    std::numeric_limits<std::uint32_t>::max())
  {
    throw std::invalid_argument("distributed frame: an image of more than 2^32 pixels");
  }
}

//------------------------------------------------------------------------------
void DistributedFrame::SetRayStops(RayStops stops)
{
  const PixelRect& r = stops.Pixels;
  const std::size_t pixels = r.Empty() ? 0 : std::size_t(r.X1 - r.X0) * std::size_t(r.Y1 - r.Y0);
  if (stops.Distance.size() != pixels)
  {
    throw std::invalid_argument("distributed frame: " + std::to_string(stops.Distance.size()) +
      " ray stops for " + std::to_string(pixels) + " pixels");
  }
  this->Stops = std::move(stops);
}

void DistributedFrame::SetShading(const ShadingModel* model)
{
  if (model && model->NeedsGradients() && this->Mode != PackageMode::Fragments)
  {
    throw std::invalid_argument("distributed frame: a shaded frame must send fragments (a "
                                "sample's shade needs its block's gradients)");
  }
  this->Shading = model && model->NeedsGradients() ? model : nullptr;
}

double DistributedFrame::StoppedLength(int x, int y, double length) const
{
  const PixelRect& r = this->Stops.Pixels;
  if (this->Stops.Distance.empty() || x < r.X0 || x >= r.X1 || y < r.Y0 || y >= r.Y1)
  {
    return length;
  }
  return std::min(
    length, this->Stops.Distance[std::size_t(y - r.Y0) * std::size_t(r.X1 - r.X0) + (x - r.X0)]);
}

//------------------------------------------------------------------------------
template <typename T>
std::vector<std::vector<std::uint8_t>> DistributedFrame::SampleBlocks(
  const std::vector<VolumeBlock<T>>& blocks, int ranks, FrameStatistics& stats) const
{
  if (ranks < 1)
  {
    throw std::invalid_argument("distributed frame: fewer than one process");
  }
  // One work item per block and tile it can cover: all its packages go to
  // one owner, and a tile of rays is enough work to amortise a caster.
  struct Item
  {
    std::size_t Block;
    std::size_t Tile;
    PixelRect Pixels;
  };
  std::vector<Item> items;
  const PixelRect& area = this->Tiles.GetArea();
  for (std::size_t b = 0; b < blocks.size(); ++b)
  {
    const VolumeBlock<T>& block = blocks[b];
    if (!block.Patches)
    {
      throw std::invalid_argument("distributed frame: a block without its patch grid");
    }
    std::array<double, 3> lo, hi;
    for (int a = 0; a < 3; ++a)
    {
      lo[a] = block.Offset[a];
      hi[a] = double(block.Offset[a]) + block.Points.cells[a];
    }
    const PixelRect cover = Intersect(this->Rays.Cover(lo, hi).Pixels, area);
    if (cover.Empty())
    {
      continue;
    }
    const std::size_t first = this->Tiles.TileOf(cover.X0, cover.Y0);
    const std::size_t last = this->Tiles.TileOf(cover.X1 - 1, cover.Y1 - 1);
    const std::size_t countX = std::size_t(this->Tiles.GetCountX());
    for (std::size_t ty = first / countX; ty <= last / countX; ++ty)
    {
      for (std::size_t tx = first % countX; tx <= last % countX; ++tx)
      {
        const std::size_t tile = ty * countX + tx;
        items.push_back({ b, tile, Intersect(this->Tiles.Tile(tile), cover) });
      }
    }
  }

  const bool fragments = this->Mode == PackageMode::Fragments;
  const int width = this->Rays.GetWidth();
  std::vector<std::vector<std::uint8_t>> itemBytes(items.size());
  std::vector<std::uint64_t> itemSamples(items.size(), 0), itemPackages(items.size(), 0),
    itemGradients(items.size(), 0);
  std::vector<double> itemSeconds(items.size(), 0.0), itemCPUSeconds(items.size(), 0.0);
  this->Parallel(items.size(),
    [&](std::size_t firstItem, std::size_t lastItem)
    {
      SampleList package;
      for (std::size_t i = firstItem; i < lastItem; ++i)
      {
        const auto itemStart = std::chrono::steady_clock::now();
        const double itemCPUStart = ThreadCPUSeconds();
        const Item& item = items[i];
        const VolumeBlock<T>& block = blocks[item.Block];
        const VolumeScene<T> scene{ block.Points, block.Patches, this->Composite, this->Settings };
        RayCaster<T> caster(scene);
        // The block's gradients, read where its ghost layers are (the
        // shader's index space is that view's: the ray moves by the offset).
        std::unique_ptr<GradientShader<T>> shader;
        if (this->Shading)
        {
          shader = std::make_unique<GradientShader<T>>(
            block.GradientPoints.values ? block.GradientPoints : block.Points, *this->Shading);
        }
        std::vector<std::uint8_t>& bytes = itemBytes[i];
        std::uint64_t samples = 0, packages = 0;
        for (int y = item.Pixels.Y0; y < item.Pixels.Y1; ++y)
        {
          for (int x = item.Pixels.X0; x < item.Pixels.X1; ++x)
          {
            IndexRay ray;
            double length;
            if (!this->Rays.Ray(x, y, ray, length))
            {
              continue;
            }
            length = this->StoppedLength(x, y, length);
            for (int a = 0; a < 3; ++a)
            {
              ray.origin[a] -= block.Offset[a];
            }
            const std::uint32_t pixel = std::uint32_t(std::size_t(y) * std::size_t(width) + x);
            if (shader)
            {
              IndexRay shaded = ray;
              for (int a = 0; a < 3; ++a)
              {
                shaded.origin[a] += block.GradientPoints.values ? block.GradientOffset[a] : 0;
              }
              shader->BeginRay(shaded);
            }
            if (fragments)
            {
              // Each run composited as it is sampled (streaming, as in one
              // process), into one fragment per run; the ray stops once
              // this block alone is opaque: whatever lies behind is hidden,
              // wherever the other blocks are.
              RayAccumulator all, run;
              std::uint32_t runSamples = 0;
              double runEntry = 0.0;
              const double threshold = this->Composite->GetSettings().TerminationOpacity;
              caster.SampleRay(ray, 0.0, length,
                [&](const Sample* s, std::size_t count, bool endOfRun)
                {
                  if (runSamples == 0 && count > 0)
                  {
                    runEntry = s[0].depth;
                  }
                  runSamples += std::uint32_t(count);
                  samples += count;
                  this->Composite->CompositeStream(s, count, run, shader.get());
                  if (!endOfRun && !run.Terminated)
                  {
                    return false;
                  }
                  if (runSamples >= 2)
                  {
                    ++packages;
                    if (run.RGBA[3] > 0.0)
                    {
                      Append(bytes,
                        FragmentRecord{ pixel, runSamples, runEntry, run.FirstHitDepth,
                          { float(run.RGBA[0]), float(run.RGBA[1]), float(run.RGBA[2]),
                            float(run.RGBA[3]) } });
                    }
                  }
                  CompositeBehind(all, run);
                  run = RayAccumulator();
                  runSamples = 0;
                  return all.Terminated || all.RGBA[3] >= threshold;
                });
              continue;
            }
            package.clear();
            caster.SampleRay(ray, 0.0, length,
              [&](const Sample* s, std::size_t count, bool endOfRun)
              {
                package.insert(package.end(), s, s + count);
                if (!endOfRun)
                {
                  return false;
                }
                samples += package.size();
                // A package of one sample has no segment.
                if (package.size() >= 2)
                {
                  ++packages;
                  Append(bytes, PackageHeader{ pixel, std::uint32_t(package.size()) });
                  const std::size_t at = bytes.size();
                  bytes.resize(at + package.size() * sizeof(Sample));
                  std::memcpy(bytes.data() + at, package.data(), package.size() * sizeof(Sample));
                }
                package.clear();
                return false;
              });
          }
        }
        itemSamples[i] = samples;
        itemPackages[i] = packages;
        itemGradients[i] = shader ? shader->GetEvaluations() : 0;
        itemSeconds[i] =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - itemStart).count();
        itemCPUSeconds[i] = ThreadCPUSeconds() - itemCPUStart;
      }
    });

  std::vector<std::vector<std::uint8_t>> outgoing(ranks);
  for (std::size_t i = 0; i < items.size(); ++i)
  {
    std::vector<std::uint8_t>& to = outgoing[TileGrid::Owner(items[i].Tile, ranks)];
    to.insert(to.end(), itemBytes[i].begin(), itemBytes[i].end());
    stats.Samples += itemSamples[i];
    stats.Packages += itemPackages[i];
    stats.GradientEvaluations += itemGradients[i];
  }
  stats.BlockSamplingSeconds.assign(blocks.size(), 0.0);
  stats.BlockSamplingCPUSeconds.assign(blocks.size(), 0.0);
  stats.BlockSamples.assign(blocks.size(), 0);
  for (std::size_t i = 0; i < items.size(); ++i)
  {
    stats.SamplingCPUSeconds += itemCPUSeconds[i];
    stats.BlockSamplingCPUSeconds[items[i].Block] += itemCPUSeconds[i];
    stats.BlockSamplingSeconds[items[i].Block] += itemSeconds[i];
    stats.BlockSamples[items[i].Block] += itemSamples[i];
  }
  for (const std::vector<std::uint8_t>& message : outgoing)
  {
    stats.BytesSent += message.size();
  }
  return outgoing;
}

//------------------------------------------------------------------------------
std::vector<std::uint8_t> DistributedFrame::CompositeTiles(
  const std::vector<std::vector<std::uint8_t>>& incoming, int rank, int ranks) const
{
  if (ranks < 1 || rank < 0 || rank >= ranks)
  {
    throw std::invalid_argument("distributed frame: rank " + std::to_string(rank) +
      " out of a frame of " + std::to_string(ranks));
  }
  const std::size_t tiles = this->Tiles.NumberOfTiles();
  const std::size_t owned = tiles > std::size_t(rank) ? (tiles - rank + ranks - 1) / ranks : 0;
  const int width = this->Rays.GetWidth();
  const bool fragments = this->Mode == PackageMode::Fragments;

  // Where each package is, bucketed by the owned tile of its pixel.
  struct Ref
  {
    std::uint32_t Pixel;
    std::uint32_t Count;
    double Depth;
    const std::uint8_t* Data; ///< the samples, or the fragment record
  };
  std::vector<std::vector<Ref>> byTile(owned);
  const PixelRect& area = this->Tiles.GetArea();
  for (const std::vector<std::uint8_t>& message : incoming)
  {
    Reader reader(message);
    while (!reader.AtEnd())
    {
      Ref ref;
      if (fragments)
      {
        const std::uint8_t* at = reader.Skip(sizeof(FragmentRecord));
        FragmentRecord f;
        std::memcpy(&f, at, sizeof f);
        ref = { f.Pixel, f.Samples, f.EntryDepth, at };
      }
      else
      {
        const PackageHeader h = reader.Read<PackageHeader>();
        const std::uint8_t* at = reader.Skip(std::size_t(h.Count) * sizeof(Sample));
        Sample front;
        std::memcpy(&front, at, sizeof front);
        ref = { h.Pixel, h.Count, h.Count > 0 ? front.depth : 0.0, at };
        if (h.Count == 0)
        {
          continue;
        }
      }
      const int x = static_cast<int>(ref.Pixel % std::uint32_t(width));
      const int y = static_cast<int>(ref.Pixel / std::uint32_t(width));
      if (x < area.X0 || x >= area.X1 || y < area.Y0 || y >= area.Y1)
      {
        throw std::runtime_error("distributed frame: a package for pixel " +
          std::to_string(ref.Pixel) + ", outside the frame's tiles");
      }
      const std::size_t tile = this->Tiles.TileOf(x, y);
      if (TileGrid::Owner(tile, ranks) != rank)
      {
        throw std::runtime_error("distributed frame: rank " + std::to_string(rank) +
          " received a package for tile " + std::to_string(tile) + ", which it does not own");
      }
      byTile[tile / ranks].push_back(ref);
    }
  }

  std::vector<std::vector<std::uint8_t>> tileBytes(owned);
  this->Parallel(owned,
    [&](std::size_t first, std::size_t last)
    {
      SampleList samples;
      for (std::size_t o = first; o < last; ++o)
      {
        std::vector<Ref>& refs = byTile[o];
        // Per pixel, front to back. Blocks do not overlap, so entry depths
        // differ; the sort is stable for ties all the same.
        std::stable_sort(refs.begin(), refs.end(),
          [](const Ref& a, const Ref& b)
          { return a.Pixel != b.Pixel ? a.Pixel < b.Pixel : a.Depth < b.Depth; });
        const std::size_t tile = o * ranks + rank;
        const PixelRect r = this->Tiles.Tile(tile);
        std::vector<PixelRecord> pixels(std::size_t(r.X1 - r.X0) * std::size_t(r.Y1 - r.Y0),
          PixelRecord{ { 0.0f, 0.0f, 0.0f, 0.0f }, std::numeric_limits<float>::infinity(), 0 });
        for (std::size_t k = 0; k < refs.size();)
        {
          const std::uint32_t pixel = refs[k].Pixel;
          RayAccumulator acc;
          std::uint32_t placed = 0;
          for (; k < refs.size() && refs[k].Pixel == pixel; ++k)
          {
            const Ref& ref = refs[k];
            placed += ref.Count;
            if (fragments)
            {
              FragmentRecord f;
              std::memcpy(&f, ref.Data, sizeof f);
              RayAccumulator back;
              back.RGBA = { f.RGBA[0], f.RGBA[1], f.RGBA[2], f.RGBA[3] };
              back.FirstHitDepth = f.FirstHitDepth;
              back.SamplesUsed = f.Samples;
              back.Terminated = back.RGBA[3] >= this->Composite->GetSettings().TerminationOpacity;
              CompositeBehind(acc, back);
            }
            else
            {
              samples.resize(ref.Count);
              std::memcpy(samples.data(), ref.Data, std::size_t(ref.Count) * sizeof(Sample));
              this->Composite->Composite(samples.data(), samples.size(), acc);
            }
          }
          const int x = static_cast<int>(pixel % std::uint32_t(width));
          const int y = static_cast<int>(pixel / std::uint32_t(width));
          PixelRecord& p = pixels[std::size_t(y - r.Y0) * std::size_t(r.X1 - r.X0) + (x - r.X0)];
          for (int c = 0; c < 4; ++c)
          {
            p.RGBA[c] = static_cast<float>(acc.RGBA[c]);
          }
          p.Depth = static_cast<float>(acc.FirstHitDepth);
          p.Samples = placed;
        }
        std::vector<std::uint8_t>& bytes = tileBytes[o];
        Append(bytes, static_cast<std::uint64_t>(tile));
        const std::size_t at = bytes.size();
        bytes.resize(at + pixels.size() * sizeof(PixelRecord));
        std::memcpy(bytes.data() + at, pixels.data(), pixels.size() * sizeof(PixelRecord));
      }
    });
  std::vector<std::uint8_t> out;
  for (const std::vector<std::uint8_t>& bytes : tileBytes)
  {
    out.insert(out.end(), bytes.begin(), bytes.end());
  }
  return out;
}

//------------------------------------------------------------------------------
void DistributedFrame::Assemble(
  const std::vector<std::vector<std::uint8_t>>& tiles, FrameImage& image) const
{
  const int width = this->Rays.GetWidth();
  image.Reset(width, this->Rays.GetHeight());
  for (const std::vector<std::uint8_t>& message : tiles)
  {
    Reader reader(message);
    while (!reader.AtEnd())
    {
      const std::uint64_t tile = reader.Read<std::uint64_t>();
      if (tile >= this->Tiles.NumberOfTiles())
      {
        throw std::runtime_error("distributed frame: a gathered tile " + std::to_string(tile) +
          " beyond the frame's " + std::to_string(this->Tiles.NumberOfTiles()));
      }
      const PixelRect r = this->Tiles.Tile(tile);
      for (int y = r.Y0; y < r.Y1; ++y)
      {
        for (int x = r.X0; x < r.X1; ++x)
        {
          const PixelRecord p = reader.Read<PixelRecord>();
          const std::size_t pixel = std::size_t(y) * std::size_t(width) + x;
          std::copy(p.RGBA, p.RGBA + 4, image.RGBA.begin() + 4 * pixel);
          image.Depth[pixel] = p.Depth;
          image.SampleCount[pixel] = p.Samples;
        }
      }
    }
  }
}

//------------------------------------------------------------------------------
template <typename T>
FrameStatistics DistributedFrame::Render(
  const std::vector<VolumeBlock<T>>& blocks, FrameCommunicator& comm, FrameImage& image) const
{
  FrameStatistics stats;
  const int rank = comm.GetRank();
  const int ranks = comm.GetSize();
  // A local phase that throws must not leave the other ranks waiting in the
  // next exchange: the ranks agree on success first.
  std::string failure;
  auto agree = [&](const char* phase)
  {
    if (!comm.AllSucceeded(failure.empty()))
    {
      throw std::runtime_error(failure.empty()
          ? std::string("distributed frame: ") + phase + " failed on another process"
          : failure);
    }
  };
  auto start = std::chrono::steady_clock::now();
  std::vector<std::vector<std::uint8_t>> outgoing;
  try
  {
    outgoing = this->SampleBlocks(blocks, ranks, stats);
  }
  catch (const std::exception& e)
  {
    failure = e.what();
  }
  // This process's own sampling time, before it waits for the others (the
  // wait is the imbalance the figure is there to show).
  stats.SamplingSeconds = Seconds(start);
  agree("sampling");
  auto report = [this](int phase)
  {
    if (this->Report)
    {
      this->Report(PhaseEnds[phase]);
    }
  };
  report(0);

  start = std::chrono::steady_clock::now();
  const std::vector<std::vector<std::uint8_t>> incoming = comm.AllToAll(outgoing);
  outgoing.clear();
  stats.ExchangeSeconds = Seconds(start);
  report(1);

  start = std::chrono::steady_clock::now();
  std::vector<std::uint8_t> tiles;
  try
  {
    tiles = this->CompositeTiles(incoming, rank, ranks);
  }
  catch (const std::exception& e)
  {
    failure = e.what();
  }
  agree("compositing");
  stats.CompositingSeconds = Seconds(start);
  report(2);

  start = std::chrono::steady_clock::now();
  stats.GatherBytes = tiles.size();
  const std::vector<std::vector<std::uint8_t>> gathered = comm.GatherToRoot(tiles);
  if (rank == 0)
  {
    this->Assemble(gathered, image);
  }
  stats.GatherSeconds = Seconds(start);
  report(3);
  return stats;
}

#define apv_DistributedFrame_INSTANTIATE(T)                                                        \
  template std::vector<std::vector<std::uint8_t>> DistributedFrame::SampleBlocks<T>(               \
    const std::vector<VolumeBlock<T>>&, int, FrameStatistics&) const;                              \
  template FrameStatistics DistributedFrame::Render<T>(                                            \
    const std::vector<VolumeBlock<T>>&, FrameCommunicator&, FrameImage&) const
apv_DistributedFrame_INSTANTIATE(char);
apv_DistributedFrame_INSTANTIATE(signed char);
apv_DistributedFrame_INSTANTIATE(unsigned char);
apv_DistributedFrame_INSTANTIATE(short);
apv_DistributedFrame_INSTANTIATE(unsigned short);
apv_DistributedFrame_INSTANTIATE(int);
apv_DistributedFrame_INSTANTIATE(unsigned int);
apv_DistributedFrame_INSTANTIATE(long);
apv_DistributedFrame_INSTANTIATE(unsigned long);
apv_DistributedFrame_INSTANTIATE(long long);
apv_DistributedFrame_INSTANTIATE(unsigned long long);
apv_DistributedFrame_INSTANTIATE(float);
apv_DistributedFrame_INSTANTIATE(double);
#undef apv_DistributedFrame_INSTANTIATE

} // namespace apv
