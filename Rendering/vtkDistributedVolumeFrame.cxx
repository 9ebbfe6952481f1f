#include "vtkDistributedVolumeFrame.h"

#include "GhostLayers.h"
#include "MPIFrameCommunicator.h"
#include "PatchGrid.h"
#include "PreintegrationTable.h"
#include "TransferFunctionTable.h"

#include "vtkCommunicator.h"
#include "vtkCompositeDataSet.h"
#include "vtkDataArray.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkMatrix3x3.h"
#include "vtkMatrix4x4.h"
#include "vtkMultiProcessController.h"
#include "vtkObjectFactory.h"
#include "vtkPremultipliedCompositer.h"
#include "vtkSmartPointer.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

vtkStandardNewMacro(vtkDistributedVolumeFrame);

namespace
{
// What each process tells the others of one block, as doubles.
struct BlockInfo
{
  double FirstPoint[3]; ///< data coordinates of its first point
  double Spacing[3];
  double Direction[9];
  double Cells[3];
  double ScalarType;
  double Range[2]; ///< finite range; [+inf, -inf] when none
};
constexpr int BlockDoubles = sizeof(BlockInfo) / sizeof(double);
static_assert(BlockDoubles == 21, "BlockInfo is doubles only");

// What each process tells the others of itself: an error flag, the hash of
// its host name, and its block count; then its blocks.
constexpr int HeaderDoubles = 3;

std::uint32_t HostHash()
{
  char name[256] = { 0 };
  if (gethostname(name, sizeof(name) - 1) != 0)
  {
    return 0;
  }
  // FNV-1a; exact in a double.
  std::uint32_t h = 2166136261u;
  for (const char* c = name; *c; ++c)
  {
    h = (h ^ static_cast<unsigned char>(*c)) * 16777619u;
  }
  return h;
}

apv::Matrix4 ToArray(vtkMatrix4x4* m)
{
  apv::Matrix4 a;
  std::copy(m->GetData(), m->GetData() + 16, a.begin());
  return a;
}

void FromArray(const apv::Matrix4& a, vtkMatrix4x4* m)
{
  m->DeepCopy(a.data());
}

// The root's shading model on every process (its lights follow the root's
// camera, which every process's rays use).
apv::ShadingModel BroadcastShading(const apv::ShadingModel& mine, vtkMultiProcessController* c)
{
  std::vector<double> m = { double(mine.Shade), mine.Ambient, mine.Diffuse, mine.Specular,
    mine.SpecularPower, double(mine.TwoSidedLighting), mine.GradientMagnitudeScale,
    mine.GradientOpacity.Minimum, mine.GradientOpacity.Maximum,
    double(mine.GradientOpacity.Values.size()), double(mine.Lights.size()) };
  m.insert(m.end(), mine.IndexToWorld.begin(), mine.IndexToWorld.end());
  m.insert(m.end(), mine.GradientOpacity.Values.begin(), mine.GradientOpacity.Values.end());
  for (const apv::DirectionalLight& l : mine.Lights)
  {
    for (const std::array<double, 3>* v : { &l.ToLight, &l.Ambient, &l.Diffuse, &l.Specular })
    {
      m.insert(m.end(), v->begin(), v->end());
    }
  }
  vtkIdType length = vtkIdType(m.size());
  if (!c->Broadcast(&length, 1, 0))
  {
    throw std::runtime_error("distributed render: broadcasting the shading failed");
  }
  m.resize(std::size_t(length));
  if (!c->Broadcast(m.data(), length, 0))
  {
    throw std::runtime_error("distributed render: broadcasting the shading failed");
  }
  apv::ShadingModel s;
  s.Shade = m[0] != 0.0;
  s.Ambient = m[1];
  s.Diffuse = m[2];
  s.Specular = m[3];
  s.SpecularPower = m[4];
  s.TwoSidedLighting = m[5] != 0.0;
  s.GradientMagnitudeScale = m[6];
  s.GradientOpacity.Minimum = m[7];
  s.GradientOpacity.Maximum = m[8];
  const std::size_t values = std::size_t(m[9]), lights = std::size_t(m[10]);
  std::size_t at = 11;
  std::copy(m.begin() + at, m.begin() + at + 9, s.IndexToWorld.begin());
  at += 9;
  s.GradientOpacity.Values.assign(m.begin() + at, m.begin() + at + values);
  at += values;
  s.Lights.resize(lights);
  for (apv::DirectionalLight& l : s.Lights)
  {
    for (std::array<double, 3>* v : { &l.ToLight, &l.Ambient, &l.Diffuse, &l.Specular })
    {
      std::copy(m.begin() + at, m.begin() + at + 3, v->begin());
      at += 3;
    }
  }
  return s;
}
} // namespace

//------------------------------------------------------------------------------
struct vtkDistributedVolumeFrame::Internals
{
  vtkSmartPointer<vtkMultiProcessController> Controller;

  struct LocalBlock
  {
    vtkImageData* Image = nullptr;
    vtkDataArray* Scalars = nullptr;
    /// Its place among the input's image blocks (blocks without a cell are
    /// left out of the frame).
    std::size_t InputIndex = 0;
    std::array<int, 3> Offset = { 0, 0, 0 };
    std::array<int, 3> Cells = { 0, 0, 0 };
    std::array<bool, 3> SharedUpper = { false, false, false };
    // Patches, kept from frame to frame while the data do not change.
    std::unique_ptr<apv::PatchGrid> Patches;
    vtkDataArray* PatchScalars = nullptr;
    vtkMTimeType PatchTime = 0;
    int PatchSize = -1;
    // Shaded frames: the block's points with a ghost layer where the
    // volume goes on beyond a face (UpdateGhosts); kept while no block
    // changes.
    apv::GhostedBlock Ghosted;
    vtkDataArray* GhostScalars = nullptr;
    vtkMTimeType GhostTime = 0;
  };
  std::vector<LocalBlock> Blocks;
  // Every process's blocks, in the order every process gathered them.
  std::vector<apv::BlockPlacement> AllBlocks;
  // The placement the ghost layers were exchanged for.
  std::vector<apv::BlockPlacement> GhostLayout;
  std::size_t InputBlocks = 0;
  WholeVolume Whole{};
  vtkSmartPointer<vtkPremultipliedCompositer> Compositer;
  Summary Last;
  // What the last frame was cast from (Render's `reuse`), and its figures.
  struct FrameKey
  {
    bool Valid = false;
    Camera View{};
    apv::ShadingModel Model;
    Path Route = Path::Packages;
    apv::PackageMode Mode = apv::PackageMode::Samples;
    int TileSize = 0;
    apv::PixelRect StopPixels{};
    std::vector<double> StopDistance;
    std::vector<std::uint64_t> Caller;
    /// Per local block: its image and scalars, and their modification times.
    std::vector<std::array<std::uint64_t, 4>> Blocks;

    bool operator==(const FrameKey& o) const
    {
      const apv::PixelRect& a = this->StopPixels;
      const apv::PixelRect& b = o.StopPixels;
      return this->Valid && o.Valid &&
        Camera::SameProjection(this->View.WorldToNDC, o.View.WorldToNDC) &&
        this->View.VolumeMatrix == o.View.VolumeMatrix && this->View.Width == o.View.Width &&
        this->View.Height == o.View.Height && this->Model == o.Model && this->Route == o.Route &&
        this->Mode == o.Mode && this->TileSize == o.TileSize && a.X0 == b.X0 && a.X1 == b.X1 &&
        a.Y0 == b.Y0 && a.Y1 == b.Y1 && this->StopDistance == o.StopDistance &&
        this->Caller == o.Caller && this->Blocks == o.Blocks;
    }
  };
  FrameKey LastKey;
  apv::FrameStatistics LastStats;

  int Rank() const { return this->Controller ? this->Controller->GetLocalProcessId() : 0; }
  int Size() const
  {
    return this->Controller ? std::max(1, this->Controller->GetNumberOfProcesses()) : 1;
  }
};

//------------------------------------------------------------------------------
vtkDistributedVolumeFrame::vtkDistributedVolumeFrame()
  : Impl(new Internals)
{
}

vtkDistributedVolumeFrame::~vtkDistributedVolumeFrame() = default;

void vtkDistributedVolumeFrame::SetController(vtkMultiProcessController* controller)
{
  if (this->Impl->Controller != controller)
  {
    this->Impl->Controller = controller;
    this->Modified();
  }
}

vtkMultiProcessController* vtkDistributedVolumeFrame::GetController() const
{
  return this->Impl->Controller;
}

const vtkDistributedVolumeFrame::Summary& vtkDistributedVolumeFrame::GetLastSummary() const
{
  return this->Impl->Last;
}

//------------------------------------------------------------------------------
vtkDistributedVolumeFrame::WholeVolume vtkDistributedVolumeFrame::Prepare(
  vtkDataObject* input, const ScalarSelection& scalarsOf)
{
  Internals& impl = *this->Impl;
  const int rank = impl.Rank();
  const int size = impl.Size();

  // This process's blocks, and the first problem with them.
  std::vector<Internals::LocalBlock> blocks;
  std::vector<double> mine(HeaderDoubles, 0.0);
  std::string problem;
  std::size_t inputBlocks = 0;
  {
    std::vector<vtkImageData*> images;
    if (auto* image = vtkImageData::SafeDownCast(input))
    {
      images.push_back(image);
    }
    else if (vtkCompositeDataSet::SafeDownCast(input))
    {
      images = vtkCompositeDataSet::GetDataSets<vtkImageData>(input);
      for (vtkDataSet* block : vtkCompositeDataSet::GetDataSets<vtkDataSet>(input))
      {
        if (!vtkImageData::SafeDownCast(block))
        {
          problem = std::string("a composite input may hold only vtkImageData blocks; process ") +
            std::to_string(rank) + " holds a " + block->GetClassName() + ": " + ResampleAdvice;
          break;
        }
      }
    }
    else if (input)
    {
      problem = std::string("the input of process ") + std::to_string(rank) + " is a " +
        input->GetClassName() +
        ": connect a vtkImageData, or a vtkPartitionedDataSet or vtkMultiBlockDataSet of them; " +
        ResampleAdvice;
    }
    else
    {
      problem = "process " + std::to_string(rank) + " has no input";
    }
    inputBlocks = images.size();
    for (std::size_t b = 0; b < images.size() && problem.empty(); ++b)
    {
      vtkImageData* image = images[b];
      int dims[3];
      image->GetDimensions(dims);
      if (dims[0] < 2 || dims[1] < 2 || dims[2] < 2)
      {
        continue; // no cell: nothing of the volume here (an empty piece)
      }
      int cellFlag = 0;
      vtkDataArray* scalars = scalarsOf(image, cellFlag);
      const std::string where =
        "block " + std::to_string(b) + " of process " + std::to_string(rank);
      if (!scalars)
      {
        problem = where + " has no scalars to render (check the selected array)";
        break;
      }
      if (cellFlag)
      {
        problem = where + ": cell scalars are not supported yet; use point scalars";
        break;
      }
      if (scalars->GetNumberOfComponents() != 1)
      {
        problem = where + ": array '" + (scalars->GetName() ? scalars->GetName() : "") + "' has " +
          std::to_string(scalars->GetNumberOfComponents()) +
          " components; only one-component scalars are supported yet";
        break;
      }
      BlockInfo info;
      int extent[6];
      image->GetExtent(extent);
      double p[3];
      image->TransformIndexToPhysicalPoint(extent[0], extent[2], extent[4], p);
      double spacing[3];
      image->GetSpacing(spacing);
      for (int a = 0; a < 3; ++a)
      {
        info.FirstPoint[a] = p[a];
        info.Spacing[a] = spacing[a];
        info.Cells[a] = dims[a] - 1;
      }
      std::copy(image->GetDirectionMatrix()->GetData(), image->GetDirectionMatrix()->GetData() + 9,
        info.Direction);
      info.ScalarType = scalars->GetDataType();
      double range[2];
      scalars->GetFiniteRange(range, 0);
      if (range[0] <= range[1] &&
        std::max(std::fabs(range[0]), std::fabs(range[1])) > apv::LargestScalarMagnitude)
      {
        problem = where + ": array '" + (scalars->GetName() ? scalars->GetName() : "") +
          "' has finite values beyond +-1e300, which overflow the interpolation: rescale the data";
        break;
      }
      info.Range[0] = range[0] <= range[1] ? range[0] : std::numeric_limits<double>::infinity();
      info.Range[1] = range[0] <= range[1] ? range[1] : -std::numeric_limits<double>::infinity();
      const double* d = &info.FirstPoint[0];
      mine.insert(mine.end(), d, d + BlockDoubles);
      Internals::LocalBlock block;
      block.Image = image;
      block.Scalars = scalars;
      block.InputIndex = b;
      for (int a = 0; a < 3; ++a)
      {
        block.Cells[a] = dims[a] - 1;
      }
      blocks.push_back(std::move(block));
    }
  }
  mine[0] = problem.empty() ? 0.0 : 1.0;
  mine[1] = HostHash();
  mine[2] = problem.empty() ? double(blocks.size()) : 0.0;
  if (!problem.empty())
  {
    mine.resize(HeaderDoubles);
  }

  // Everybody's, on everybody.
  std::vector<double> all = mine;
  std::vector<vtkIdType> lengths(size, vtkIdType(mine.size())), offsets(size, 0);
  if (size > 1)
  {
    const vtkIdType length = vtkIdType(mine.size());
    if (!impl.Controller->AllGather(&length, lengths.data(), 1))
    {
      throw std::runtime_error("distributed render: gathering the block counts failed");
    }
    vtkIdType total = 0;
    for (int r = 0; r < size; ++r)
    {
      offsets[r] = total;
      total += lengths[r];
    }
    all.assign(std::size_t(total), 0.0);
    if (!impl.Controller->AllGatherV(
          mine.data(), all.data(), vtkIdType(mine.size()), lengths.data(), offsets.data()))
    {
      throw std::runtime_error("distributed render: gathering the blocks failed");
    }
  }

  // Every process checks the same gathered data, so all reach the same verdict.
  struct Gathered
  {
    int Rank;
    int Index;
    BlockInfo Info;
    std::array<long long, 3> Grid; ///< first point on the common grid
  };
  std::vector<Gathered> gathered;
  int ranksHere = 0;
  for (int r = 0; r < size; ++r)
  {
    const double* header = all.data() + offsets[r];
    if (header[0] != 0.0)
    {
      throw std::runtime_error(problem.empty() ? "distributed render: the input of process " +
            std::to_string(r) + " is invalid (its error says why)"
                                               : "distributed render: " + problem);
    }
    ranksHere += header[1] == mine[1] ? 1 : 0;
    const int count = static_cast<int>(header[2]);
    for (int b = 0; b < count; ++b)
    {
      Gathered g;
      g.Rank = r;
      g.Index = b;
      std::copy(header + HeaderDoubles + b * BlockDoubles,
        header + HeaderDoubles + (b + 1) * BlockDoubles, &g.Info.FirstPoint[0]);
      gathered.push_back(g);
    }
  }
  if (gathered.empty())
  {
    throw std::runtime_error("distributed render: no process holds a block with a cell");
  }
  auto name = [](const Gathered& g)
  { return "block " + std::to_string(g.Index) + " of process " + std::to_string(g.Rank); };
  const BlockInfo& first = gathered.front().Info;
  for (const Gathered& g : gathered)
  {
    for (int a = 0; a < 3; ++a)
    {
      if (!(std::fabs(g.Info.Spacing[a] - first.Spacing[a]) <=
            1e-9 * std::max(std::fabs(first.Spacing[a]), std::fabs(g.Info.Spacing[a]))))
      {
        std::ostringstream text;
        text << "distributed render: " << name(g) << " has spacing " << g.Info.Spacing[0] << " "
             << g.Info.Spacing[1] << " " << g.Info.Spacing[2] << ", " << name(gathered.front())
             << " " << first.Spacing[0] << " " << first.Spacing[1] << " " << first.Spacing[2]
             << ": all blocks must lie on one grid";
        throw std::runtime_error(text.str());
      }
    }
    for (int k = 0; k < 9; ++k)
    {
      if (!(std::fabs(g.Info.Direction[k] - first.Direction[k]) <= 1e-9))
      {
        throw std::runtime_error("distributed render: " + name(g) + " and " +
          name(gathered.front()) + " have different direction matrices");
      }
    }
    if (g.Info.ScalarType != first.ScalarType)
    {
      throw std::runtime_error("distributed render: " + name(g) + " and " + name(gathered.front()) +
        " have scalars of different types");
    }
  }
  // First points on the common grid: D^-1 (p - p0) / spacing, whole numbers.
  vtkNew<vtkMatrix3x3> inverse;
  inverse->DeepCopy(first.Direction);
  inverse->Invert();
  std::array<long long, 3> lowest = { std::numeric_limits<long long>::max(),
    std::numeric_limits<long long>::max(), std::numeric_limits<long long>::max() };
  for (Gathered& g : gathered)
  {
    double delta[3], grid[3];
    for (int a = 0; a < 3; ++a)
    {
      delta[a] = g.Info.FirstPoint[a] - first.FirstPoint[a];
    }
    inverse->MultiplyPoint(delta, grid);
    for (int a = 0; a < 3; ++a)
    {
      const double steps = grid[a] / first.Spacing[a];
      const double whole = std::round(steps);
      if (!(std::fabs(steps - whole) <= 1e-4) || std::fabs(whole) > 1e9)
      {
        std::ostringstream text;
        text << "distributed render: " << name(g) << " starts " << steps
             << " spacings from the first block along axis " << a
             << ", not a whole number: the blocks are not on one grid";
        throw std::runtime_error(text.str());
      }
      g.Grid[a] = static_cast<long long>(whole);
      lowest[a] = std::min(lowest[a], g.Grid[a]);
    }
  }
  WholeVolume whole{};
  std::array<long long, 3> highest = { 0, 0, 0 };
  for (Gathered& g : gathered)
  {
    for (int a = 0; a < 3; ++a)
    {
      g.Grid[a] -= lowest[a];
      highest[a] = std::max(highest[a], g.Grid[a] + static_cast<long long>(g.Info.Cells[a]));
    }
  }
  for (int a = 0; a < 3; ++a)
  {
    if (highest[a] > std::numeric_limits<int>::max() / 2)
    {
      throw std::runtime_error("distributed render: the blocks span more than 2^30 cells");
    }
    whole.Cells[a] = static_cast<int>(highest[a]);
  }
  whole.CellsHeld = 0;
  for (const Gathered& g : gathered)
  {
    whole.CellsHeld += static_cast<long long>(g.Info.Cells[0]) * g.Info.Cells[1] * g.Info.Cells[2];
  }
  // No two blocks share a cell. Shared faces: where one block's upper face
  // is another's lower face, over a piece of positive area.
  std::vector<std::array<bool, 3>> shared(gathered.size(), { false, false, false });
  for (std::size_t i = 0; i < gathered.size(); ++i)
  {
    for (std::size_t j = i + 1; j < gathered.size(); ++j)
    {
      const Gathered& a = gathered[i];
      const Gathered& b = gathered[j];
      long long overlap[3];
      for (int k = 0; k < 3; ++k)
      {
        overlap[k] =
          std::min(a.Grid[k] + (long long)a.Info.Cells[k], b.Grid[k] + (long long)b.Info.Cells[k]) -
          std::max(a.Grid[k], b.Grid[k]);
      }
      if (overlap[0] > 0 && overlap[1] > 0 && overlap[2] > 0)
      {
        throw std::runtime_error("distributed render: " + name(a) + " and " + name(b) +
          " overlap (they share cells, not just a face): each process must hold its own part "
          "(its piece of the extent split, or its blocks); to render the same whole image on "
          "every process alone, set the mapper's controller to null");
      }
      for (int k = 0; k < 3; ++k)
      {
        const int u = (k + 1) % 3, v = (k + 2) % 3;
        if (overlap[k] == 0 && overlap[u] > 0 && overlap[v] > 0)
        {
          // Touching along axis k: the lower one shares its upper face.
          (a.Grid[k] < b.Grid[k] ? shared[i] : shared[j])[k] = true;
        }
      }
    }
  }

  // The whole volume's index space: its first point is the lowest grid point.
  vtkNew<vtkMatrix4x4> indexToPhysical;
  for (int r = 0; r < 3; ++r)
  {
    double origin = first.FirstPoint[r];
    for (int c = 0; c < 3; ++c)
    {
      const double column = first.Direction[3 * r + c] * first.Spacing[c];
      indexToPhysical->SetElement(r, c, column);
      origin += column * double(lowest[c]);
    }
    indexToPhysical->SetElement(r, 3, origin);
  }
  whole.IndexToPhysical = ToArray(indexToPhysical);
  whole.Range[0] = std::numeric_limits<double>::infinity();
  whole.Range[1] = -std::numeric_limits<double>::infinity();
  for (const Gathered& g : gathered)
  {
    whole.Range[0] = std::min(whole.Range[0], g.Info.Range[0]);
    whole.Range[1] = std::max(whole.Range[1], g.Info.Range[1]);
  }
  if (!(whole.Range[0] <= whole.Range[1]))
  {
    throw std::runtime_error("distributed render: the scalars hold no finite value on any "
                             "process: nothing to render");
  }
  whole.RanksOnThisNode = std::max(1, ranksHere);
  whole.ScalarType = static_cast<int>(first.ScalarType);
  whole.NumberOfBlocks = static_cast<int>(gathered.size());
  whole.NumberOfLocalBlocks = static_cast<int>(blocks.size());
  // One box per process: its blocks (disjoint) fill their bounding box.
  whole.EveryProcessIsOneBox = true;
  for (int r = 0; r < size && whole.EveryProcessIsOneBox; ++r)
  {
    std::array<long long, 3> lo = { std::numeric_limits<long long>::max(),
      std::numeric_limits<long long>::max(), std::numeric_limits<long long>::max() };
    std::array<long long, 3> hi = { std::numeric_limits<long long>::min(),
      std::numeric_limits<long long>::min(), std::numeric_limits<long long>::min() };
    double cells = 0.0;
    for (const Gathered& g : gathered)
    {
      if (g.Rank != r)
      {
        continue;
      }
      cells += g.Info.Cells[0] * g.Info.Cells[1] * g.Info.Cells[2];
      for (int a = 0; a < 3; ++a)
      {
        lo[a] = std::min(lo[a], g.Grid[a]);
        hi[a] = std::max(hi[a], g.Grid[a] + static_cast<long long>(g.Info.Cells[a]));
      }
    }
    if (cells > 0.0)
    {
      whole.EveryProcessIsOneBox =
        cells == double(hi[0] - lo[0]) * double(hi[1] - lo[1]) * double(hi[2] - lo[2]);
    }
  }

  // Keep the patches of blocks that did not change.
  std::size_t local = 0;
  for (std::size_t i = 0; i < gathered.size(); ++i)
  {
    if (gathered[i].Rank != rank)
    {
      continue;
    }
    Internals::LocalBlock& block = blocks[local++];
    for (int a = 0; a < 3; ++a)
    {
      block.Offset[a] = static_cast<int>(gathered[i].Grid[a]);
    }
    block.SharedUpper = shared[i];
    for (Internals::LocalBlock& old : impl.Blocks)
    {
      if (old.Image == block.Image && old.Patches && old.PatchScalars == block.Scalars &&
        old.Cells == block.Cells)
      {
        block.Patches = std::move(old.Patches);
        block.PatchScalars = old.PatchScalars;
        block.PatchTime = old.PatchTime;
        block.PatchSize = old.PatchSize;
        block.Ghosted = std::move(old.Ghosted);
        block.GhostScalars = old.GhostScalars;
        block.GhostTime = old.GhostTime;
        break;
      }
    }
  }
  impl.AllBlocks.clear();
  for (const Gathered& g : gathered)
  {
    impl.AllBlocks.push_back(
      { g.Rank, g.Grid, { int(g.Info.Cells[0]), int(g.Info.Cells[1]), int(g.Info.Cells[2]) } });
  }
  impl.Blocks = std::move(blocks);
  impl.InputBlocks = inputBlocks;
  impl.Whole = whole;
  return whole;
}

//------------------------------------------------------------------------------
void vtkDistributedVolumeFrame::UpdatePatches(int patchSize, const apv::TransferFunctionTable& tf)
{
  for (Internals::LocalBlock& block : this->Impl->Blocks)
  {
    const bool stale = !block.Patches || block.PatchScalars != block.Scalars ||
      block.PatchTime < block.Scalars->GetMTime() || block.PatchSize != patchSize;
    if (stale)
    {
      block.Patches.reset(new apv::PatchGrid(block.Cells, patchSize));
      const std::array<std::ptrdiff_t, 3> strides = { 1, block.Cells[0] + 1,
        static_cast<std::ptrdiff_t>(block.Cells[0] + 1) * (block.Cells[1] + 1) };
      switch (block.Scalars->GetDataType())
      {
        vtkTemplateMacro(block.Patches->ComputeStatistics(apv::PatchView<VTK_TT>{
          static_cast<const VTK_TT*>(block.Scalars->GetVoidPointer(0)), strides, block.Cells }));
        default:
          throw std::runtime_error(
            std::string("unsupported scalar type ") + block.Scalars->GetDataTypeAsString());
      }
      block.PatchScalars = block.Scalars;
      block.PatchTime = block.Scalars->GetMTime();
      block.PatchSize = patchSize;
    }
    block.Patches->SetSharedUpperFaces(block.SharedUpper);
    // Cheap (one query per patch), and the transfer function may have changed.
    block.Patches->ComputeVisibility(
      [&tf](double lo, double hi) { return tf.RangeHasOpacity(lo, hi); });
  }
}

//------------------------------------------------------------------------------
void vtkDistributedVolumeFrame::BuildTable(apv::PreintegrationTable& table,
  const apv::TransferFunctionTable& tf, const apv::PreintegrationSettings& settings, int numThreads,
  const apv::PreintegrationTable::Progress& progress)
{
  Internals& impl = *this->Impl;
  const int size = impl.Size();
  if (size == 1)
  {
    table.Build(tf, settings, numThreads, progress);
    return;
  }
  const int rank = impl.Rank();
  const int blocks =
    apv::PreintegrationTable::NumberOfSliceBlocks(settings.Quantizer.GetNumberOfSlices());
  std::string failure;
  try
  {
    table.BuildPart(
      tf, settings, numThreads, apv::PreintegrationTable::PartOf(rank, size, blocks), progress);
  }
  catch (const std::exception& e)
  {
    failure = e.what();
  }
  // Agree before the broadcasts: a process that failed must not leave the
  // others waiting for its part.
  int ok = failure.empty() ? 1 : 0, all = 0;
  impl.Controller->AllReduce(&ok, &all, 1, vtkCommunicator::MIN_OP);
  if (all != 1)
  {
    throw std::runtime_error(failure.empty()
        ? "distributed render: building the table failed on another process"
        : failure);
  }
  for (int r = 0; r < size; ++r)
  {
    for (const apv::PreintegrationTable::Span& span :
      table.PartStorage(apv::PreintegrationTable::PartOf(r, size, blocks)))
    {
      // In pieces of 2^28 floats: MPI counts are ints.
      constexpr std::size_t Piece = std::size_t(1) << 28;
      for (std::size_t at = 0; at < span.Count; at += Piece)
      {
        if (!impl.Controller->Broadcast(
              span.Floats + at, vtkIdType(std::min(Piece, span.Count - at)), r))
        {
          throw std::runtime_error("distributed render: broadcasting the table failed");
        }
      }
    }
  }
  table.SetBuilt();
}

//------------------------------------------------------------------------------
void vtkDistributedVolumeFrame::UpdateGhosts()
{
  Internals& impl = *this->Impl;
  const int size = impl.Size();
  // A layer is stale when any block of any process changed: the
  // neighbours' values are in it. Decided together, as the exchange is.
  int stale = impl.GhostLayout == impl.AllBlocks ? 0 : 1;
  for (const Internals::LocalBlock& b : impl.Blocks)
  {
    stale |=
      b.Ghosted.Values.empty() || b.GhostScalars != b.Scalars || b.GhostTime < b.Scalars->GetMTime()
      ? 1
      : 0;
  }
  int anyStale = stale;
  if (size > 1 && !impl.Controller->AllReduce(&stale, &anyStale, 1, vtkCommunicator::MAX_OP))
  {
    throw std::runtime_error("distributed render: agreeing on the ghost layers failed");
  }
  if (!anyStale)
  {
    return;
  }
  const apv::GhostLayers layers(impl.AllBlocks, impl.Whole.Cells, impl.Rank(),
    std::size_t(vtkDataArray::GetDataTypeSize(impl.Whole.ScalarType)));
  std::vector<const void*> values;
  for (const Internals::LocalBlock& b : impl.Blocks)
  {
    values.push_back(b.Scalars->GetVoidPointer(0));
  }
  apv::MPIFrameCommunicator comm(impl.Controller && size > 1 ? impl.Controller.Get() : nullptr);
  // The copies (a block's size each) and the messages are made before the
  // exchange, which a process that failed to make them must not leave the
  // others waiting in.
  std::string failure;
  std::vector<apv::GhostedBlock> ghosted;
  std::vector<std::vector<std::uint8_t>> outgoing;
  try
  {
    ghosted = layers.Copy(values);
    outgoing = layers.Pack(values, size);
  }
  catch (const std::exception& e)
  {
    failure = e.what();
  }
  // Both agreements are reached alike on every process (each is a
  // reduction), so all make the same collective calls.
  const bool prepared = comm.AllSucceeded(failure.empty());
  if (prepared)
  {
    const std::vector<std::vector<std::uint8_t>> incoming = comm.AllToAll(outgoing);
    try
    {
      layers.Unpack(incoming, ghosted);
    }
    catch (const std::exception& e)
    {
      failure = e.what();
    }
  }
  // The others go on to the frame's next exchange: they must hear of it.
  if (!prepared || !comm.AllSucceeded(failure.empty()))
  {
    for (Internals::LocalBlock& b : impl.Blocks)
    {
      b.Ghosted = {};
    }
    throw std::runtime_error(failure.empty()
        ? "distributed render: the ghost layers failed on another process"
        : "distributed render: " + failure);
  }
  for (std::size_t i = 0; i < impl.Blocks.size(); ++i)
  {
    impl.Blocks[i].Ghosted = std::move(ghosted[i]);
    impl.Blocks[i].GhostScalars = impl.Blocks[i].Scalars;
    impl.Blocks[i].GhostTime = impl.Blocks[i].Scalars->GetMTime();
  }
  impl.GhostLayout = impl.AllBlocks;
}

//------------------------------------------------------------------------------
apv::DistributedFrame::RayStops vtkDistributedVolumeFrame::StopsAtGeometry(
  const apv::CameraRays& rays, const apv::PixelRect& area, const GeometryDepth& geometry)
{
  Internals& impl = *this->Impl;
  const int size = impl.Size();
  apv::DistributedFrame::RayStops stops;
  // The area is the same on every process (the root's rays, the whole
  // volume), so an empty one is skipped by all alike.
  if (area.Empty())
  {
    return stops;
  }
  const std::size_t count = std::size_t(area.X1 - area.X0) * std::size_t(area.Y1 - area.Y0);
  std::vector<float> depth;
  int mine = geometry && geometry(area, depth) ? 1 : 0;
  if (mine && depth.size() != count)
  {
    vtkWarningMacro("process " << impl.Rank() << " read " << depth.size()
                               << " depths of its opaque geometry for " << count
                               << " pixels: its geometry does not stop the rays");
    mine = 0;
  }
  int any = mine;
  if (size > 1 && !impl.Controller->AllReduce(&mine, &any, 1, vtkCommunicator::MAX_OP))
  {
    throw std::runtime_error("distributed render: reducing the opaque geometry flags failed");
  }
  if (!any)
  {
    return stops;
  }
  if (!mine)
  {
    depth.assign(count, 1.0f);
  }
  if (size > 1)
  {
    std::vector<float> nearest(count);
    if (!impl.Controller->AllReduce(
          depth.data(), nearest.data(), vtkIdType(count), vtkCommunicator::MIN_OP))
    {
      throw std::runtime_error("distributed render: reducing the opaque geometry's depth failed");
    }
    depth.swap(nearest);
  }
  stops.Pixels = area;
  stops.Distance.resize(count);
  std::size_t k = 0;
  for (int y = area.Y0; y < area.Y1; ++y)
  {
    for (int x = area.X0; x < area.X1; ++x, ++k)
    {
      stops.Distance[k] = rays.StopDistance(x, y, depth[k]);
    }
  }
  return stops;
}

//------------------------------------------------------------------------------
void vtkDistributedVolumeFrame::ForgetLastFrame()
{
  this->Impl->LastKey = Internals::FrameKey();
}

//------------------------------------------------------------------------------
bool vtkDistributedVolumeFrame::Camera::SameProjection(const apv::Matrix4& a, const apv::Matrix4& b)
{
  double largest = 0.0, difference = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k)
  {
    largest = std::max(largest, std::abs(a[k]));
    difference = std::max(difference, std::abs(a[k] - b[k]));
  }
  return difference <= 1e-7 * largest;
}

//------------------------------------------------------------------------------
apv::FrameStatistics vtkDistributedVolumeFrame::Render(const Camera& camera,
  const apv::RaySettings& settings, const apv::Compositor& compositor, Path path,
  apv::PackageMode mode, int tileSize, const apv::ParallelFor& parallel, apv::FrameImage& image,
  const apv::DistributedFrame::Progress& progress, apv::Footprint* footprintOut,
  const GeometryDepth& geometry, const apv::ShadingModel& shading,
  const std::vector<std::uint64_t>* reuse)
{
  Internals& impl = *this->Impl;
  const int size = impl.Size();
  // The root's camera and image size, for every process.
  Camera view = camera;
  if (size > 1)
  {
    double message[34];
    std::copy(view.WorldToNDC.begin(), view.WorldToNDC.end(), message);
    std::copy(view.VolumeMatrix.begin(), view.VolumeMatrix.end(), message + 16);
    message[32] = view.Width;
    message[33] = view.Height;
    if (!impl.Controller->Broadcast(message, 34, 0))
    {
      throw std::runtime_error("distributed render: broadcasting the camera failed");
    }
    std::copy(message, message + 16, view.WorldToNDC.begin());
    std::copy(message + 16, message + 32, view.VolumeMatrix.begin());
    view.Width = static_cast<int>(message[32]);
    view.Height = static_cast<int>(message[33]);
  }

  vtkNew<vtkMatrix4x4> worldToNDC, ndcToWorld, indexToNDC, ndcToIndex, volume, indexToPhysical;
  FromArray(view.WorldToNDC, worldToNDC);
  FromArray(view.VolumeMatrix, volume);
  FromArray(impl.Whole.IndexToPhysical, indexToPhysical);
  vtkMatrix4x4::Invert(worldToNDC, ndcToWorld);
  vtkMatrix4x4::Multiply4x4(volume, indexToPhysical, indexToNDC);
  vtkMatrix4x4::Multiply4x4(worldToNDC, indexToNDC, indexToNDC);
  vtkMatrix4x4::Invert(indexToNDC, ndcToIndex);
  const apv::CameraRays rays(
    ToArray(ndcToWorld), ToArray(ndcToIndex), ToArray(indexToNDC), view.Width, view.Height);
  const apv::Footprint footprint = rays.Cover({ 0.0, 0.0, 0.0 },
    { double(impl.Whole.Cells[0]), double(impl.Whole.Cells[1]), double(impl.Whole.Cells[2]) });
  if (footprintOut)
  {
    *footprintOut = footprint;
  }
  // Shaded: the root's model, gradients from ghost layers, and fragments
  // (a sample's shade needs the gradients of the block that holds it).
  const apv::ShadingModel model = size > 1 ? BroadcastShading(shading, impl.Controller) : shading;
  const bool shaded = model.NeedsGradients();
  if (shaded)
  {
    this->UpdateGhosts();
    mode = apv::PackageMode::Fragments;
  }
  else
  {
    // An unshaded frame needs no gradient: the ghosted copies (a block's
    // size each) go, and a shaded frame exchanges them again (every process
    // sees the same model, so all do).
    for (Internals::LocalBlock& b : impl.Blocks)
    {
      b.Ghosted = {};
    }
  }
  apv::DistributedFrame frame(
    rays, footprint.Pixels, tileSize, settings, compositor, mode, parallel);
  frame.SetProgress(progress);
  frame.SetShading(&model);
  // A process's geometry depth is of its own view: it stops the root's
  // rays only when that view is the root's.
  const bool ownSize = camera.Width == view.Width && camera.Height == view.Height;
  const bool ownView = Camera::SameProjection(camera.WorldToNDC, view.WorldToNDC);
  if (geometry && !ownSize)
  {
    vtkWarningMacro("process " << impl.Rank() << " renders " << camera.Width << " x "
                               << camera.Height << " pixels, the root " << view.Width << " x "
                               << view.Height << ": its opaque geometry does not stop the rays");
  }
  GeometryDepth stopping = ownSize ? geometry : GeometryDepth();
  if (geometry && ownSize && !ownView)
  {
    // Said only by a process that has some geometry in its view.
    stopping = [this, &geometry](const apv::PixelRect& pixels, std::vector<float>& depth)
    {
      if (geometry(pixels, depth))
      {
        vtkWarningMacro("process " << this->Impl->Rank()
                                   << " has another camera than the root's, whose rays every "
                                      "process casts: its opaque geometry does not stop them");
      }
      return false;
    };
  }
  apv::DistributedFrame::RayStops stops =
    this->StopsAtGeometry(rays, frame.GetTiles().GetArea(), stopping);
  frame.SetRayStops(stops);

  // The same rays through the same blocks, stopped at the same geometry
  // and composited alike, make the same image, which the caller kept. Every
  // input of the image is local to some process (its blocks, and what the
  // caller's `reuse` says: the transfer functions, the mapper's options),
  // so the frame is cast again as soon as one process saw a change.
  Internals::FrameKey key;
  key.View = view;
  key.Model = model;
  key.Route = path;
  key.Mode = mode;
  key.TileSize = tileSize;
  key.StopPixels = stops.Pixels;
  key.StopDistance = stops.Distance;
  if (reuse)
  {
    key.Caller = *reuse;
  }
  for (const Internals::LocalBlock& b : impl.Blocks)
  {
    key.Blocks.push_back({ reinterpret_cast<std::uintptr_t>(b.Image), b.Image->GetMTime(),
      reinterpret_cast<std::uintptr_t>(b.Scalars), b.Scalars->GetMTime() });
  }
  key.Valid = reuse != nullptr;
  int unchanged = key == impl.LastKey ? 1 : 0;
  int everywhere = unchanged;
  if (size > 1 && !impl.Controller->AllReduce(&unchanged, &everywhere, 1, vtkCommunicator::MIN_OP))
  {
    throw std::runtime_error("distributed render: reducing the reuse flags failed");
  }
  if (everywhere)
  {
    impl.Last.ImageReused = true;
    return impl.LastStats;
  }
  // Until this frame succeeds, no frame reuses anything.
  impl.LastKey = Internals::FrameKey();
  impl.Last.ImageReused = false;
  impl.Last.IntermixedGeometry = !stops.Distance.empty();

  apv::MPIFrameCommunicator comm(impl.Controller && size > 1 ? impl.Controller.Get() : nullptr);
  apv::FrameStatistics stats;
  auto render = [&](auto* tag)
  {
    using T = std::remove_pointer_t<decltype(tag)>;
    std::vector<apv::VolumeBlock<T>> blocks;
    for (const Internals::LocalBlock& b : impl.Blocks)
    {
      const std::array<std::ptrdiff_t, 3> strides = { 1, b.Cells[0] + 1,
        static_cast<std::ptrdiff_t>(b.Cells[0] + 1) * (b.Cells[1] + 1) };
      apv::VolumeBlock<T> block{
        apv::PatchView<T>{ static_cast<const T*>(b.Scalars->GetVoidPointer(0)), strides, b.Cells },
        b.Offset, b.Patches.get()
      };
      if (shaded)
      {
        const std::array<int, 3>& g = b.Ghosted.Points;
        block.GradientPoints = { reinterpret_cast<const T*>(b.Ghosted.Values.data()),
          { 1, g[0], static_cast<std::ptrdiff_t>(g[0]) * g[1] }, { g[0] - 1, g[1] - 1, g[2] - 1 } };
        block.GradientOffset = b.Ghosted.Low;
      }
      blocks.push_back(block);
    }
    if (path == Path::Packages)
    {
      stats = frame.Render(blocks, comm, image);
      return;
    }
    // This process's region on its own, then the images in depth order.
    if (!impl.Whole.EveryProcessIsOneBox)
    {
      throw std::runtime_error("distributed render: compositing whole images needs the blocks "
                               "of every process to form one box; composite packages instead");
    }
    auto start = std::chrono::steady_clock::now();
    std::string failure;
    apv::FrameImage local;
    // Fragments: each run is composited as it is sampled, so a ray stops
    // inside this region once the region alone is opaque (samples would be
    // placed to the back of the region and composited afterwards).
    apv::DistributedFrame alone(rays, footprint.Pixels, tileSize, settings, compositor,
      apv::PackageMode::Fragments, parallel);
    alone.SetRayStops(std::move(stops));
    alone.SetShading(&model);
    try
    {
      alone.Assemble({ alone.CompositeTiles(alone.SampleBlocks(blocks, 1, stats), 0, 1) }, local);
    }
    catch (const std::exception& e)
    {
      failure = e.what();
    }
    // Before the wait for the others (the wait is the imbalance).
    stats.SamplingSeconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!comm.AllSucceeded(failure.empty()))
    {
      throw std::runtime_error(
        failure.empty() ? "distributed render: sampling failed on another process" : failure);
    }
    // The packages path's marks: sampling done, then the images' exchange
    // (the compositer) and the gather.
    const auto report = [&progress](int phase)
    {
      if (progress)
      {
        progress(apv::DistributedFrame::PhaseEnds[phase]);
      }
    };
    report(0);
    start = std::chrono::steady_clock::now();
    // The footprint's pixels only: outside it every process is empty.
    const apv::PixelRect& r = footprint.Pixels;
    const vtkIdType count = vtkIdType(std::max(0, r.X1 - r.X0)) * std::max(0, r.Y1 - r.Y0);
    vtkNew<vtkFloatArray> colors, depths;
    colors->SetNumberOfComponents(4);
    colors->SetNumberOfTuples(count);
    depths->SetNumberOfTuples(count);
    auto each = [&](auto&& visit)
    {
      vtkIdType k = 0;
      for (int y = r.Y0; y < r.Y1; ++y)
      {
        for (int x = r.X0; x < r.X1; ++x, ++k)
        {
          visit(std::size_t(y) * std::size_t(view.Width) + std::size_t(x), k);
        }
      }
    };
    each(
      [&](std::size_t p, vtkIdType k)
      {
        std::copy(
          local.RGBA.begin() + 4 * p, local.RGBA.begin() + 4 * p + 4, colors->GetPointer(4 * k));
        depths->SetValue(k, local.Depth[p]);
      });
    if (!impl.Compositer)
    {
      impl.Compositer = vtkSmartPointer<vtkPremultipliedCompositer>::New();
    }
    impl.Compositer->SetController(impl.Controller);
    impl.Compositer->SetTerminationOpacity(compositor.GetSettings().TerminationOpacity);
    impl.Compositer->CompositeBuffer(colors, depths, nullptr, nullptr);
    stats.ExchangeSeconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    stats.BytesSent = static_cast<std::uint64_t>(impl.Compositer->GetLastBytesSent());
    report(2);
    if (impl.Rank() == 0)
    {
      image = std::move(local);
      each(
        [&](std::size_t p, vtkIdType k)
        {
          std::copy(
            colors->GetPointer(4 * k), colors->GetPointer(4 * k) + 4, image.RGBA.begin() + 4 * p);
          image.Depth[p] = depths->GetValue(k);
        });
    }
  };
  switch (impl.Whole.ScalarType)
  {
    vtkTemplateMacro(render(static_cast<VTK_TT*>(nullptr)));
    default:
      throw std::runtime_error("distributed render: unsupported scalar type");
  }

  // The load-balance figures, on every process.
  double minimum[2] = { stats.SamplingSeconds, double(stats.Samples) };
  double maximum[5] = { stats.SamplingSeconds, stats.ExchangeSeconds, stats.CompositingSeconds,
    stats.GatherSeconds, double(stats.Samples) };
  double sums[4] = { double(stats.Samples), double(stats.BytesSent), double(stats.GatherBytes),
    double(stats.GradientEvaluations) };
  if (size > 1)
  {
    double reduced[5];
    impl.Controller->AllReduce(minimum, reduced, 2, vtkCommunicator::MIN_OP);
    std::copy(reduced, reduced + 2, minimum);
    impl.Controller->AllReduce(maximum, reduced, 5, vtkCommunicator::MAX_OP);
    std::copy(reduced, reduced + 5, maximum);
    impl.Controller->AllReduce(sums, reduced, 4, vtkCommunicator::SUM_OP);
    std::copy(reduced, reduced + 4, sums);
  }
  impl.Last.SamplingSecondsMin = minimum[0];
  impl.Last.SamplingSecondsMax = maximum[0];
  impl.Last.ExchangeSecondsMax = maximum[1];
  impl.Last.CompositingSecondsMax = maximum[2];
  impl.Last.GatherSecondsMax = maximum[3];
  impl.Last.Samples = sums[0];
  impl.Last.SamplesMin = minimum[1];
  impl.Last.SamplesMax = maximum[4];
  impl.Last.BytesSent = sums[1];
  impl.Last.GatherBytes = sums[2];
  impl.Last.GradientEvaluations = sums[3];
  // Per process, and per local block in the input's order.
  const double local[3] = { stats.SamplingSeconds, double(stats.Samples),
    stats.SamplingCPUSeconds };
  std::vector<double> all(3 * std::size_t(size), 0.0);
  if (size > 1)
  {
    impl.Controller->AllGather(local, all.data(), 3);
  }
  else
  {
    std::copy(local, local + 3, all.begin());
  }
  impl.Last.SamplingSecondsPerProcess.resize(std::size_t(size));
  impl.Last.SamplesPerProcess.resize(std::size_t(size));
  impl.Last.SamplingCPUSecondsPerProcess.resize(std::size_t(size));
  for (std::size_t r = 0; r < std::size_t(size); ++r)
  {
    impl.Last.SamplingSecondsPerProcess[r] = all[3 * r];
    impl.Last.SamplesPerProcess[r] = all[3 * r + 1];
    impl.Last.SamplingCPUSecondsPerProcess[r] = all[3 * r + 2];
  }
  impl.Last.BlockSamplingSeconds.assign(impl.InputBlocks, 0.0);
  impl.Last.BlockSamplingCPUSeconds.assign(impl.InputBlocks, 0.0);
  impl.Last.BlockSamples.assign(impl.InputBlocks, 0.0);
  for (std::size_t b = 0; b < impl.Blocks.size() && b < stats.BlockSamples.size(); ++b)
  {
    impl.Last.BlockSamplingCPUSeconds[impl.Blocks[b].InputIndex] = stats.BlockSamplingCPUSeconds[b];
    impl.Last.BlockSamplingSeconds[impl.Blocks[b].InputIndex] = stats.BlockSamplingSeconds[b];
    impl.Last.BlockSamples[impl.Blocks[b].InputIndex] = double(stats.BlockSamples[b]);
  }
  impl.LastStats = stats;
  impl.LastKey = std::move(key);
  return stats;
}

//------------------------------------------------------------------------------
void vtkDistributedVolumeFrame::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Controller: " << this->Impl->Controller.Get() << "\n";
  os << indent << "LocalBlocks: " << this->Impl->Blocks.size() << "\n";
}
