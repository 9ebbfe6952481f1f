#include "SceneFile.h"

#include "vtkMarschnerLobbSource.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkCommand.h"
#include "vtkDataArray.h"
#include "vtkExtentTranslator.h"
#include "vtkExtractVOI.h"
#include "vtkImageReader2.h"
#include "vtkMetaImageReader.h"
#include "vtkNIFTIImageReader.h"
#include "vtkNew.h"
#include "vtkNrrdReader.h"
#include "vtkObjectFactory.h"
#include "vtkOutputWindow.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkSmartPointer.h"
#include "vtkStructuredPoints.h"
#include "vtkStructuredPointsReader.h"
#include "vtkXMLDataElement.h"
#include "vtkXMLImageDataReader.h"
#include "vtkXMLUtilities.h"

#include <archive.h>
#include <archive_entry.h>
#include <nlohmann/json.hpp>
#include <zfp.h>

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <type_traits>

// Address or thread sanitizer (both refuse RTLD_DEEPBIND, below): GCC says
// __SANITIZE_ADDRESS__ / __SANITIZE_THREAD__, clang __has_feature(...).
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define APV_SANITIZER_RUNTIME 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define APV_SANITIZER_RUNTIME 1
#endif
#endif
#ifndef APV_SANITIZER_RUNTIME
#define APV_SANITIZER_RUNTIME 0
#endif

namespace apvScenes
{
namespace
{
using Json = nlohmann::json;
namespace fs = std::filesystem;

/// Reads typed values out of one JSON object and names the key in every
/// error: "scene.json: camera.position: expected an array of 3 numbers".
class ObjectReader
{
public:
  ObjectReader(const std::string& file, const std::string& prefix, const Json& object)
    : File(file)
    , Prefix(prefix)
    , Object(object)
  {
    if (!object.is_object())
    {
      this->Fail(prefix.empty() ? "the document" : prefix.substr(0, prefix.size() - 1),
        "expected a JSON object");
    }
  }

  [[noreturn]] void Fail(const std::string& key, const std::string& what) const
  {
    throw SceneError(this->File + ": " + key + ": " + what);
  }
  std::string Name(const std::string& key) const { return this->Prefix + key; }

  bool Has(const std::string& key) const
  {
    this->Known.insert(key);
    return this->Object.contains(key);
  }
  const Json& Get(const std::string& key) const
  {
    if (!this->Has(key))
    {
      this->Fail(this->Name(key), "missing key");
    }
    return this->Object.at(key);
  }

  double Number(const std::string& key) const
  {
    const Json& v = this->Get(key);
    if (!v.is_number() || !std::isfinite(v.get<double>()))
    {
      this->Fail(this->Name(key), "expected a finite number");
    }
    return v.get<double>();
  }
  double Number(const std::string& key, double fallback) const
  {
    return this->Has(key) ? this->Number(key) : fallback;
  }
  long long Integer(const std::string& key) const
  {
    const Json& v = this->Get(key);
    if (!v.is_number_integer())
    {
      this->Fail(this->Name(key), "expected an integer");
    }
    return v.get<long long>();
  }
  bool Boolean(const std::string& key, bool fallback) const
  {
    if (!this->Has(key))
    {
      return fallback;
    }
    const Json& v = this->Get(key);
    if (!v.is_boolean())
    {
      this->Fail(this->Name(key), "expected true or false");
    }
    return v.get<bool>();
  }
  std::string String(const std::string& key) const
  {
    const Json& v = this->Get(key);
    if (!v.is_string())
    {
      this->Fail(this->Name(key), "expected a string");
    }
    return v.get<std::string>();
  }
  std::string String(const std::string& key, const std::string& fallback) const
  {
    return this->Has(key) ? this->String(key) : fallback;
  }
  template <std::size_t N>
  std::array<double, N> Numbers(const std::string& key) const
  {
    return NumbersOf<N>(this->Get(key), this->Name(key));
  }
  template <std::size_t N>
  std::array<double, N> NumbersOf(const Json& v, const std::string& name) const
  {
    const std::string what = "expected an array of " + std::to_string(N) + " finite numbers";
    if (!v.is_array() || v.size() != N)
    {
      this->Fail(name, what);
    }
    std::array<double, N> out;
    for (std::size_t i = 0; i < N; ++i)
    {
      if (!v[i].is_number() || !std::isfinite(v[i].get<double>()))
      {
        this->Fail(name, what);
      }
      out[i] = v[i].get<double>();
    }
    return out;
  }
  template <std::size_t N>
  std::array<int, N> Integers(const std::string& key, long long lo, long long hi) const
  {
    const Json& v = this->Get(key);
    const std::string what = "expected an array of " + std::to_string(N) + " integers in [" +
      std::to_string(lo) + ", " + std::to_string(hi) + "]";
    if (!v.is_array() || v.size() != N)
    {
      this->Fail(this->Name(key), what);
    }
    std::array<int, N> out;
    for (std::size_t i = 0; i < N; ++i)
    {
      if (!v[i].is_number_integer() || v[i].get<long long>() < lo || v[i].get<long long>() > hi)
      {
        this->Fail(this->Name(key), what);
      }
      out[i] = static_cast<int>(v[i].get<long long>());
    }
    return out;
  }
  ObjectReader Child(const std::string& key) const
  {
    return ObjectReader(this->File, this->Name(key) + ".", this->Get(key));
  }

  /// Every key of the object must have been asked for: an unknown key is
  /// most often a typo, which would otherwise change the image silently.
  void RejectUnknownKeys() const
  {
    for (auto it = this->Object.begin(); it != this->Object.end(); ++it)
    {
      if (!this->Known.count(it.key()))
      {
        this->Fail(this->Name(it.key()), "unknown key");
      }
    }
  }

private:
  std::string File;
  std::string Prefix;
  const Json& Object;
  mutable std::set<std::string> Known;
};

struct TypeInfo
{
  const char* Name;
  int VTKType;
  int Bytes;
};
constexpr TypeInfo Types[] = { { "uint8", VTK_UNSIGNED_CHAR, 1 }, { "int8", VTK_SIGNED_CHAR, 1 },
  { "uint16", VTK_UNSIGNED_SHORT, 2 }, { "int16", VTK_SHORT, 2 }, { "uint32", VTK_UNSIGNED_INT, 4 },
  { "int32", VTK_INT, 4 }, { "uint64", VTK_UNSIGNED_LONG_LONG, 8 }, { "int64", VTK_LONG_LONG, 8 },
  { "float32", VTK_FLOAT, 4 }, { "float64", VTK_DOUBLE, 8 } };

const TypeInfo* FindType(const std::string& name)
{
  for (const TypeInfo& t : Types)
  {
    if (name == t.Name)
    {
      return &t;
    }
  }
  return nullptr;
}

std::string TypeNames()
{
  std::string names;
  for (const TypeInfo& t : Types)
  {
    names += names.empty() ? "" : ", ";
    names += t.Name;
  }
  return names;
}

const char* const Formats[] = { "zfp", "raw", "vtk", "vti", "mhd", "nrrd", "nifti", "inv3",
  "marschner-lobb" };

std::string FormatFromExtension(const std::string& file)
{
  std::string name = fs::path(file).filename().string();
  std::transform(name.begin(), name.end(), name.begin(), ::tolower);
  auto ends = [&name](const std::string& s)
  { return name.size() >= s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0; };
  if (ends(".nii") || ends(".nii.gz"))
    return "nifti";
  if (ends(".nhdr"))
    return "nrrd";
  for (const char* format : Formats)
  {
    if (ends(std::string(".") + format))
      return format;
  }
  return "";
}

/// Turns VTK errors of a reader into an exception naming the file.
class ReaderErrors : public vtkCommand
{
public:
  static ReaderErrors* New() { return new ReaderErrors; }
  void Execute(vtkObject*, unsigned long, void* data) override
  {
    if (this->Text.empty() && data)
    {
      this->Text = static_cast<const char*>(data);
    }
  }
  std::string Text;
};

/// Installed while a reader runs: records the first error or warning VTK
/// reports through its output window. Warnings of VTK's templated read
/// loops ("File operation failed") are generic, tied to no object, so no
/// observer on the reader sees them. Not passed on: VTK's logger has
/// printed the message already, and the error thrown carries it. Another
/// thread's message during a read would count as the reader's: a spurious
/// error, never a silently wrong volume.
class RecordingOutputWindow : public vtkOutputWindow
{
public:
  static RecordingOutputWindow* New();
  vtkTypeMacro(RecordingOutputWindow, vtkOutputWindow);
  void DisplayErrorText(const char* text) override { this->Record(text); }
  void DisplayWarningText(const char* text) override { this->Record(text); }
  void DisplayGenericWarningText(const char* text) override { this->Record(text); }
  std::string Text;

private:
  void Record(const char* text)
  {
    if (this->Text.empty() && text)
    {
      this->Text = text;
    }
  }
};
vtkStandardNewMacro(RecordingOutputWindow);

/// Puts `window` in place of VTK's output window, and the previous one
/// back at the end of the scope.
class OutputWindowScope
{
public:
  explicit OutputWindowScope(vtkOutputWindow* window)
    : Previous(vtkOutputWindow::GetInstance())
  {
    vtkOutputWindow::SetInstance(window);
  }
  ~OutputWindowScope() { vtkOutputWindow::SetInstance(this->Previous); }
  OutputWindowScope(const OutputWindowScope&) = delete;
  OutputWindowScope& operator=(const OutputWindowScope&) = delete;

private:
  vtkSmartPointer<vtkOutputWindow> Previous;
};

[[noreturn]] void FailVolume(const std::string& file, const std::string& what)
{
  throw SceneError("volume file '" + file + "': " + what);
}

std::uintmax_t FileSize(const std::string& file)
{
  std::error_code error;
  const std::uintmax_t size = fs::file_size(file, error);
  if (error || !fs::is_regular_file(file))
  {
    FailVolume(file, "cannot be read (" + (error ? error.message() : "not a file") + ")");
  }
  return size;
}

std::vector<char> ReadWholeFile(const std::string& file)
{
  const std::uintmax_t size = FileSize(file);
  std::vector<char> bytes(size);
  std::ifstream in(file, std::ios::binary);
  if (!in || !in.read(bytes.data(), static_cast<std::streamsize>(size)))
  {
    FailVolume(file, "cannot be read");
  }
  return bytes;
}

vtkSmartPointer<vtkImageData> NewImage(
  const std::array<int, 3>& dims, int vtkType, vtkSmartPointer<vtkDataArray>& values)
{
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(dims[0], dims[1], dims[2]);
  values.TakeReference(vtkDataArray::CreateDataArray(vtkType));
  values->SetName("values");
  values->SetNumberOfComponents(1);
  values->SetNumberOfTuples(static_cast<vtkIdType>(dims[0]) * dims[1] * dims[2]);
  image->GetPointData()->SetScalars(values);
  return image;
}

/// Raw bytes (already read, header skipped) into an image of `dims`,
/// swapped to the host's byte order.
vtkSmartPointer<vtkImageData> ImageFromBytes(
  const char* bytes, const std::array<int, 3>& dims, const TypeInfo& type, bool littleEndian)
{
  vtkSmartPointer<vtkDataArray> values;
  vtkSmartPointer<vtkImageData> image = NewImage(dims, type.VTKType, values);
  const std::size_t count = static_cast<std::size_t>(values->GetNumberOfTuples());
  char* out = static_cast<char*>(values->GetVoidPointer(0));
  std::memcpy(out, bytes, count * type.Bytes);
  const bool hostLittle = []
  {
    const std::uint16_t one = 1;
    char first;
    std::memcpy(&first, &one, 1);
    return first == 1;
  }();
  if (type.Bytes > 1 && hostLittle != littleEndian)
  {
    for (std::size_t i = 0; i < count; ++i)
    {
      std::reverse(out + i * type.Bytes, out + (i + 1) * type.Bytes);
    }
  }
  return image;
}

/// The limits ReadSceneFile and ReadVolume both check.
constexpr int MaxDimension = 1 << 20;
constexpr int MaxZfpPrecision = 64; // zfp's fixed-precision mode: 1 to 64 bit planes

std::size_t VoxelCount(const std::array<int, 3>& dims)
{
  return static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
}

/// What ReadVolume needs of a description, checked as ReadSceneFile checks
/// a scene's (a caller may fill one in by hand: the fuzzer found a zfp
/// description without dims read through an empty optional), and a volume
/// that fits in this machine's memory (a zfp stream of any dims may be
/// short, so its size does not bound them as a raw file's does).
void CheckDescription(const VolumeDescription& v, const TypeInfo* type)
{
  const bool headerless = v.Format == "raw" || v.Format == "zfp";
  if (headerless && !type)
  {
    throw SceneError("volume.type: " +
      (v.Type.empty() ? std::string("missing") : "'" + v.Type + "' is not one of " + TypeNames()) +
      " (" + v.Format + " needs it)");
  }
  if (!v.Dims && (headerless || v.Format == "marschner-lobb"))
  {
    throw SceneError("volume.dims: missing (" + v.Format + " needs it)");
  }
  if (v.Dims)
  {
    for (int d : *v.Dims)
    {
      if (d < 1 || d > MaxDimension)
      {
        throw SceneError("volume.dims: " + std::to_string(d) + " is not an integer in [1, " +
          std::to_string(MaxDimension) + "]");
      }
    }
  }
  if (v.Format == "zfp" && (v.ZfpPrecision < 1 || v.ZfpPrecision > MaxZfpPrecision))
  {
    throw SceneError(
      "volume.zfp_precision: " + std::to_string(v.ZfpPrecision) + " is not an integer in [1, 64]");
  }
  if (v.Format == "raw" && v.HeaderBytes < 0)
  {
    throw SceneError("volume.header_bytes: " + std::to_string(v.HeaderBytes) + " is negative");
  }
  if (v.Dims && (headerless || v.Format == "marschner-lobb"))
  {
    const double bytes = double(VoxelCount(*v.Dims)) * (type ? type->Bytes : 4);
    const double memory = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGE_SIZE));
    if (memory > 0.0 && bytes > memory)
    {
      const std::array<int, 3>& d = *v.Dims;
      throw SceneError("volume.dims " + std::to_string(d[0]) + " x " + std::to_string(d[1]) +
        " x " + std::to_string(d[2]) + " take " + std::to_string(bytes / 1e9) +
        " GB, more than this machine's " + std::to_string(memory / 1e9) + " GB of memory");
    }
  }
}

vtkSmartPointer<vtkImageData> ReadRaw(
  const VolumeDescription& v, const TypeInfo& type, const int* piece)
{
  const std::uintmax_t size = FileSize(v.File);
  const std::uintmax_t expected =
    static_cast<std::uintmax_t>(v.HeaderBytes) + VoxelCount(*v.Dims) * type.Bytes;
  if (size != expected)
  {
    FailVolume(v.File,
      "holds " + std::to_string(size) + " bytes, but volume.dims and volume.type (" + v.Type +
        ") with volume.header_bytes " + std::to_string(v.HeaderBytes) + " need " +
        std::to_string(expected));
  }
  const std::array<int, 3>& dims = *v.Dims;
  if (!piece)
  {
    const std::vector<char> bytes = ReadWholeFile(v.File);
    return ImageFromBytes(bytes.data() + v.HeaderBytes, dims, type, v.LittleEndian);
  }
  // The piece's slices only: x fastest, so slices [z0, z1] are one run of
  // bytes.
  const std::size_t slice = std::size_t(dims[0]) * dims[1] * type.Bytes;
  const std::array<int, 3> slab = { dims[0], dims[1], piece[5] - piece[4] + 1 };
  std::vector<char> bytes(slice * slab[2]);
  std::ifstream in(v.File, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(v.HeaderBytes + slice * std::size_t(piece[4])));
  if (!in || !in.read(bytes.data(), static_cast<std::streamsize>(bytes.size())))
  {
    FailVolume(v.File, "cannot be read");
  }
  vtkSmartPointer<vtkImageData> image = ImageFromBytes(bytes.data(), slab, type, v.LittleEndian);
  image->SetExtent(0, dims[0] - 1, 0, dims[1] - 1, piece[4], piece[5]);
  return image;
}

/// The zfp library, loaded with its own symbols first. ParaView's processes
/// (pvbatch, pvpython, the GUI) load libcfitsio, which exports
/// stream_open, stream_close, stream_size and stream_flush too; libzfp
/// calls its own through the PLT, so a libzfp linked the usual way, or
/// loaded with the plugin, would run cfitsio's functions on zfp's bit
/// streams (found as a crash in stream_open under pvbatch). RTLD_DEEPBIND
/// makes libzfp, and this code through dlsym, use zfp's own.
struct ZfpLibrary
{
  decltype(&zfp_field_3d) field_3d = nullptr;
  decltype(&zfp_field_free) field_free = nullptr;
  decltype(&zfp_stream_open) stream_open = nullptr;
  decltype(&zfp_stream_close) stream_close = nullptr;
  decltype(&zfp_stream_set_precision) set_precision = nullptr;
  decltype(&zfp_stream_maximum_size) maximum_size = nullptr;
  decltype(&zfp_stream_set_bit_stream) set_bit_stream = nullptr;
  decltype(&zfp_stream_rewind) rewind = nullptr;
  decltype(&zfp_stream_align) align = nullptr;
  decltype(&zfp_stream_compressed_size) compressed_size = nullptr;
  decltype(&zfp_decompress) decompress = nullptr;
  decltype(&zfp_decode_block_float_3) decode_block_float_3 = nullptr;
  decltype(&zfp_decode_block_double_3) decode_block_double_3 = nullptr;
  decltype(&::stream_open) bitstream_open = nullptr;
  decltype(&::stream_close) bitstream_close = nullptr;
  std::string Error;

  static const ZfpLibrary& Get()
  {
    static const ZfpLibrary library;
    return library;
  }

private:
  ZfpLibrary()
  {
    int flags = RTLD_NOW | RTLD_LOCAL;
#if !APV_SANITIZER_RUNTIME
    // (The sanitizers refuse RTLD_DEEPBIND; their builds load no cfitsio.)
    flags |= RTLD_DEEPBIND;
#endif
    void* handle = dlopen(APV_ZFP_LIBRARY, flags);
    if (!handle)
    {
      const char* why = dlerror();
      this->Error = std::string("cannot load the zfp library " APV_ZFP_LIBRARY ": ") +
        (why ? why : "unknown error");
      return;
    }
    const auto bind = [&](auto& function, const char* name)
    {
      function = reinterpret_cast<std::remove_reference_t<decltype(function)>>(dlsym(handle, name));
      if (!function && this->Error.empty())
      {
        this->Error = std::string("the zfp library " APV_ZFP_LIBRARY " has no ") + name;
      }
    };
    bind(this->field_3d, "zfp_field_3d");
    bind(this->field_free, "zfp_field_free");
    bind(this->stream_open, "zfp_stream_open");
    bind(this->stream_close, "zfp_stream_close");
    bind(this->set_precision, "zfp_stream_set_precision");
    bind(this->maximum_size, "zfp_stream_maximum_size");
    bind(this->set_bit_stream, "zfp_stream_set_bit_stream");
    bind(this->rewind, "zfp_stream_rewind");
    bind(this->align, "zfp_stream_align");
    bind(this->compressed_size, "zfp_stream_compressed_size");
    bind(this->decompress, "zfp_decompress");
    bind(this->decode_block_float_3, "zfp_decode_block_float_3");
    bind(this->decode_block_double_3, "zfp_decode_block_double_3");
    bind(this->bitstream_open, "stream_open");
    bind(this->bitstream_close, "stream_close");
  }
};

/// A headerless zfp stream in fixed-precision mode, as `zfp -z ... -p N`
/// writes it (values x fastest).
// Decodes the stream block by block (4 x 4 x 4 values, x fastest, blocks
// in raster order, edge blocks padded as zfp pads them), keeping the
// values of slices [z0, z1] in `out` (dims[0] x dims[1] x (z1 - z0 + 1)).
// Returns the bytes of stream read.
template <typename T>
std::size_t DecodeSlices(
  const ZfpLibrary& lib, zfp_stream* zfp, const std::array<int, 3>& dims, int z0, int z1, T* out)
{
  T block[64];
  const std::size_t nx = std::size_t(dims[0]), ny = std::size_t(dims[1]);
  for (int bz = 0; bz < dims[2]; bz += 4)
  {
    for (int by = 0; by < dims[1]; by += 4)
    {
      for (int bx = 0; bx < dims[0]; bx += 4)
      {
        if constexpr (std::is_same_v<T, float>)
        {
          lib.decode_block_float_3(zfp, block);
        }
        else
        {
          lib.decode_block_double_3(zfp, block);
        }
        for (int z = bz; z < std::min(bz + 4, dims[2]); ++z)
        {
          if (z < z0 || z > z1)
          {
            continue;
          }
          for (int y = by; y < std::min(by + 4, dims[1]); ++y)
          {
            for (int x = bx; x < std::min(bx + 4, dims[0]); ++x)
            {
              out[(std::size_t(z - z0) * ny + y) * nx + x] =
                block[(z - bz) * 16 + (y - by) * 4 + (x - bx)];
            }
          }
        }
      }
    }
  }
  // As zfp_decompress ends a stream: on the next whole word.
  lib.align(zfp);
  return lib.compressed_size(zfp);
}

vtkSmartPointer<vtkImageData> ReadZfp(
  const VolumeDescription& v, const TypeInfo& type, const int* piece)
{
  if (type.VTKType != VTK_FLOAT && type.VTKType != VTK_DOUBLE)
  {
    throw SceneError("volume.type: a zfp stream holds float32 or float64, not " + v.Type);
  }
  const std::vector<char> bytes = ReadWholeFile(v.File);
  const std::array<int, 3>& dims = *v.Dims;
  vtkSmartPointer<vtkDataArray> values;
  const int z0 = piece ? piece[4] : 0, z1 = piece ? piece[5] : dims[2] - 1;
  vtkSmartPointer<vtkImageData> image =
    NewImage({ dims[0], dims[1], z1 - z0 + 1 }, type.VTKType, values);
  const ZfpLibrary& lib = ZfpLibrary::Get();
  if (!lib.Error.empty())
  {
    FailVolume(v.File, lib.Error);
  }
  const zfp_type zt = type.VTKType == VTK_FLOAT ? zfp_type_float : zfp_type_double;
  std::unique_ptr<zfp_field, decltype(&zfp_field_free)> field(
    lib.field_3d(values->GetVoidPointer(0), zt, dims[0], dims[1], dims[2]), lib.field_free);
  std::unique_ptr<zfp_stream, decltype(&zfp_stream_close)> zfp(
    lib.stream_open(nullptr), lib.stream_close);
  lib.set_precision(zfp.get(), static_cast<unsigned>(v.ZfpPrecision));
  // The decoder reads whole 64-bit words and trusts the stream to be long
  // enough: decode from a zero-padded copy of the largest size these dims
  // can take, then check how much of it the stream used.
  const std::size_t maximum = lib.maximum_size(zfp.get(), field.get());
  std::vector<std::uint64_t> buffer((std::max(maximum, bytes.size()) + 7) / 8 + 1, 0);
  if (!bytes.empty()) // an empty file's data() may be null (found by the fuzzer)
  {
    std::memcpy(buffer.data(), bytes.data(), bytes.size());
  }
  std::unique_ptr<bitstream, decltype(&stream_close)> stream(
    lib.bitstream_open(buffer.data(), buffer.size() * 8), lib.bitstream_close);
  lib.set_bit_stream(zfp.get(), stream.get());
  lib.rewind(zfp.get());
  std::size_t used = 0;
  if (!piece)
  {
    used = lib.decompress(zfp.get(), field.get());
  }
  else
  {
    // Every process decodes the whole stream, so that every process checks
    // its length and agrees on the verdict.
    used = type.VTKType == VTK_FLOAT
      ? DecodeSlices(lib, zfp.get(), dims, z0, z1, static_cast<float*>(values->GetVoidPointer(0)))
      : DecodeSlices(lib, zfp.get(), dims, z0, z1, static_cast<double*>(values->GetVoidPointer(0)));
    image->SetExtent(0, dims[0] - 1, 0, dims[1] - 1, z0, z1);
  }
  // The stream ends on a whole word; the file may or may not be padded to it.
  const std::size_t fileWords = (bytes.size() + 7) / 8;
  if (used == 0 || (used + 7) / 8 != fileWords)
  {
    FailVolume(v.File,
      "holds " + std::to_string(bytes.size()) + " bytes, but a zfp stream of volume.dims " +
        std::to_string(dims[0]) + " x " + std::to_string(dims[1]) + " x " +
        std::to_string(dims[2]) + " " + v.Type + " at volume.zfp_precision " +
        std::to_string(v.ZfpPrecision) + " takes " + std::to_string(used) +
        " bytes: the dims, type or precision do not match the file");
  }
  return image;
}

/// Runs a VTK reader and returns its image, or throws with the reader's
/// first error or warning. VTK's readers report a file shorter than its
/// header says as a warning ("Error reading binary data!", "File operation
/// failed") and go on with whatever was in memory: an image that would
/// render silently wrong.
template <typename Reader>
vtkSmartPointer<vtkImageData> RunReader(Reader* reader, const std::string& file)
{
  FileSize(file); // names a missing file before the reader's own message does
  vtkNew<ReaderErrors> errors;
  reader->AddObserver(vtkCommand::ErrorEvent, errors);
  reader->AddObserver(vtkCommand::WarningEvent, errors);
  reader->SetFileName(file.c_str());
  vtkNew<RecordingOutputWindow> generic;
  {
    const OutputWindowScope scope(generic);
    reader->Update();
  }
  vtkImageData* image = vtkImageData::SafeDownCast(reader->GetOutputDataObject(0));
  if (!errors->Text.empty() || !generic->Text.empty())
  {
    std::string text = errors->Text.empty() ? generic->Text : errors->Text;
    std::replace(text.begin(), text.end(), '\n', ' ');
    FailVolume(file, "the reader failed: " + text);
  }
  if (!image || image->GetNumberOfPoints() == 0)
  {
    FailVolume(file, "holds no image data");
  }
  auto copy = vtkSmartPointer<vtkImageData>::New();
  copy->ShallowCopy(image);
  return copy;
}

/// MetaImage's reader (metaIO) reads a data file shorter than DimSize and
/// ElementType need with no VTK error or warning (it prints "data not read
/// completely" and keeps what was in memory), so the length of uncompressed
/// data is checked here: in the data file the header names (after its
/// HeaderSize), or after the header for ElementDataFile = LOCAL. Lists and
/// file patterns (one file per slice) and compressed data are left to the
/// reader.
void CheckMetaImageData(const std::string& file, vtkImageData* image)
{
  std::ifstream in(file, std::ios::binary);
  std::string line, dataFile;
  bool compressed = false;
  long long headerSize = 0;
  while (dataFile.empty() && std::getline(in, line))
  {
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos)
    {
      continue;
    }
    auto trim = [](std::string t)
    {
      const std::size_t b = t.find_first_not_of(" \t\r");
      const std::size_t e = t.find_last_not_of(" \t\r");
      return b == std::string::npos ? std::string() : t.substr(b, e - b + 1);
    };
    const std::string key = trim(line.substr(0, eq));
    const std::string value = trim(line.substr(eq + 1));
    if (key == "CompressedData")
    {
      compressed = value == "True" || value == "true" || value == "1";
    }
    else if (key == "HeaderSize")
    {
      headerSize = std::atoll(value.c_str());
    }
    else if (key == "ElementDataFile")
    {
      dataFile = value;
    }
  }
  vtkDataArray* scalars = image->GetPointData()->GetScalars();
  if (compressed || dataFile.empty() || !scalars || dataFile.find('%') != std::string::npos ||
    dataFile.rfind("LIST", 0) == 0)
  {
    return;
  }
  const std::uintmax_t needed = static_cast<std::uintmax_t>(scalars->GetNumberOfValues()) *
    static_cast<std::uintmax_t>(scalars->GetDataTypeSize());
  std::uintmax_t available = 0;
  std::string where;
  if (dataFile == "LOCAL")
  {
    const std::streamoff end = in.tellg();
    available = end < 0 ? 0 : FileSize(file) - static_cast<std::uintmax_t>(end);
    where = "after its header";
  }
  else
  {
    const fs::path path = fs::path(dataFile).is_absolute()
      ? fs::path(dataFile)
      : fs::path(file).parent_path() / dataFile;
    const std::uintmax_t size = FileSize(path.string());
    available = headerSize > 0
      ? (size > static_cast<std::uintmax_t>(headerSize) ? size - headerSize : 0)
      : size;
    where = "in its data file '" + path.string() + "'";
  }
  if (available < needed)
  {
    FailVolume(file,
      "has " + std::to_string(available) + " bytes of data " + where + ", but its DimSize and " +
        "ElementType need " + std::to_string(needed) +
        ": the data is truncated or the header is wrong");
  }
}

/// VTK's XML image reader, which keeps the extents of the pieces it read
/// (a protected member of vtkXMLStructuredDataReader) where
/// CheckXMLImagePieces can see them.
class PieceExtentsXMLImageReader : public vtkXMLImageDataReader
{
public:
  static PieceExtentsXMLImageReader* New();
  vtkTypeMacro(PieceExtentsXMLImageReader, vtkXMLImageDataReader);

  /// The extents of the file's pieces, as its last read found them.
  std::vector<std::array<long long, 6>> GetPieceExtents() const
  {
    std::vector<std::array<long long, 6>> pieces;
    for (int p = 0; this->PieceExtents && p < this->NumberOfPieces; ++p)
    {
      const int* e = this->PieceExtents + 6 * p;
      pieces.push_back({ e[0], e[1], e[2], e[3], e[4], e[5] });
    }
    return pieces;
  }

protected:
  PieceExtentsXMLImageReader() = default;
  ~PieceExtentsXMLImageReader() override = default;

private:
  PieceExtentsXMLImageReader(const PieceExtentsXMLImageReader&) = delete;
  void operator=(const PieceExtentsXMLImageReader&) = delete;
};
vtkStandardNewMacro(PieceExtentsXMLImageReader);

/// VTK's XML image reader fills only the points its pieces hold: a
/// WholeExtent larger than its pieces (a damaged header) reads with no
/// error as an image whose other points are whatever was in memory. So the
/// pieces' cells must add up to the whole extent's (structured pieces
/// share faces, not cells), each inside it. The extents are the ones the
/// reader itself parsed: no second pass over the file.
void CheckXMLImagePieces(
  const std::string& file, PieceExtentsXMLImageReader* reader, vtkImageData* image)
{
  const std::vector<std::array<long long, 6>> pieces = reader->GetPieceExtents();
  if (pieces.empty())
  {
    return;
  }
  int read[6];
  image->GetExtent(read);
  const std::array<long long, 6> whole{ read[0], read[1], read[2], read[3], read[4], read[5] };
  auto cells = [](const std::array<long long, 6>& e)
  {
    long long n = 1;
    for (int a = 0; a < 3; ++a)
    {
      n *= std::max(1LL, e[2 * a + 1] - e[2 * a]);
    }
    return n;
  };
  long long covered = 0;
  for (std::size_t p = 0; p < pieces.size(); ++p)
  {
    const std::array<long long, 6>& e = pieces[p];
    for (int a = 0; a < 3; ++a)
    {
      if (e[2 * a] < whole[2 * a] || e[2 * a + 1] > whole[2 * a + 1] || e[2 * a] > e[2 * a + 1])
      {
        FailVolume(file, "piece " + std::to_string(p) + " lies outside its WholeExtent");
      }
    }
    covered += cells(e);
  }
  if (covered != cells(whole))
  {
    FailVolume(file,
      "its pieces hold " + std::to_string(covered) + " cells, its WholeExtent " +
        std::to_string(cells(whole)) + ": the file is damaged (the points no piece holds would " +
        "be read as whatever was in memory)");
  }
}

// InVesalius 3 projects: a gzip'd tar with main.plist (the matrix's dtype,
// shape z y x, spacing x y z) and the raw matrix it names.
std::map<std::string, std::string> ReadArchiveMembers(
  const std::string& file, const std::vector<std::string>& names)
{
  std::unique_ptr<archive, decltype(&archive_read_free)> a(archive_read_new(), &archive_read_free);
  archive_read_support_filter_all(a.get());
  archive_read_support_format_all(a.get());
  if (archive_read_open_filename(a.get(), file.c_str(), 1 << 16) != ARCHIVE_OK)
  {
    FailVolume(
      file, std::string("cannot be opened as an archive: ") + archive_error_string(a.get()));
  }
  std::map<std::string, std::string> found;
  archive_entry* entry = nullptr;
  while (archive_read_next_header(a.get(), &entry) == ARCHIVE_OK)
  {
    const std::string name = fs::path(archive_entry_pathname(entry)).filename().string();
    if (std::find(names.begin(), names.end(), name) == names.end())
    {
      continue;
    }
    std::string data(static_cast<std::size_t>(archive_entry_size(entry)), '\0');
    const la_ssize_t got = archive_read_data(a.get(), data.data(), data.size());
    if (got < 0 || static_cast<std::size_t>(got) != data.size())
    {
      FailVolume(file, "member " + name + " is truncated");
    }
    found[name] = std::move(data);
  }
  return found;
}

vtkXMLDataElement* PlistValue(vtkXMLDataElement* dict, const std::string& key)
{
  for (int i = 0; dict && i + 1 < dict->GetNumberOfNestedElements(); ++i)
  {
    vtkXMLDataElement* k = dict->GetNestedElement(i);
    if (std::string(k->GetName()) == "key" && k->GetCharacterData() && key == k->GetCharacterData())
    {
      return dict->GetNestedElement(i + 1);
    }
  }
  return nullptr;
}

vtkSmartPointer<vtkImageData> ReadInv3(VolumeDescription v)
{
  std::map<std::string, std::string> members = ReadArchiveMembers(v.File, { "main.plist" });
  if (!members.count("main.plist"))
  {
    FailVolume(v.File, "is not an InVesalius 3 project (no main.plist)");
  }
  vtkSmartPointer<vtkXMLDataElement> plist;
  plist.TakeReference(vtkXMLUtilities::ReadElementFromString(members["main.plist"].c_str()));
  vtkXMLDataElement* dict = plist ? plist->FindNestedElementWithName("dict") : nullptr;
  vtkXMLDataElement* matrix = PlistValue(dict, "matrix");
  vtkXMLDataElement* dtype = PlistValue(matrix, "dtype");
  vtkXMLDataElement* name = PlistValue(matrix, "filename");
  vtkXMLDataElement* shape = PlistValue(matrix, "shape");
  vtkXMLDataElement* spacing = PlistValue(dict, "spacing");
  auto numbers = [](vtkXMLDataElement* array, std::array<double, 3>& out)
  {
    if (!array || array->GetNumberOfNestedElements() != 3)
      return false;
    for (int i = 0; i < 3; ++i)
    {
      const char* text = array->GetNestedElement(i)->GetCharacterData();
      if (!text)
        return false;
      out[i] = std::atof(text);
    }
    return true;
  };
  std::array<double, 3> zyx{}, xyz{};
  if (!dtype || !dtype->GetCharacterData() || !name || !name->GetCharacterData() ||
    !numbers(shape, zyx) || !numbers(spacing, xyz))
  {
    FailVolume(v.File, "main.plist lacks the matrix dtype, filename, shape or spacing");
  }
  const std::array<int, 3> dims = { static_cast<int>(zyx[2]), static_cast<int>(zyx[1]),
    static_cast<int>(zyx[0]) };
  const TypeInfo* type = FindType(dtype->GetCharacterData());
  if (!type)
  {
    FailVolume(v.File, std::string("matrix dtype '") + dtype->GetCharacterData() + "' unknown");
  }
  if (v.Dims && *v.Dims != dims)
  {
    throw SceneError("volume.dims do not match the project's matrix shape");
  }
  members = ReadArchiveMembers(v.File, { name->GetCharacterData() });
  const std::string& raw = members[name->GetCharacterData()];
  if (raw.size() != VoxelCount(dims) * type->Bytes)
  {
    FailVolume(v.File,
      std::string("member ") + name->GetCharacterData() + " holds " + std::to_string(raw.size()) +
        " bytes, not the " + std::to_string(VoxelCount(dims) * type->Bytes) +
        " its shape and dtype need");
  }
  vtkSmartPointer<vtkImageData> image = ImageFromBytes(raw.data(), dims, *type, true);
  image->SetSpacing(xyz.data());
  return image;
}

vtkSmartPointer<vtkImageData> ReadMarschnerLobb(const VolumeDescription& v)
{
  vtkNew<vtkMarschnerLobbSource> source;
  source->SetDimensions((*v.Dims)[0], (*v.Dims)[1], (*v.Dims)[2]);
  if (!v.Type.empty())
  {
    source->SetOutputScalarType(VTKTypeOf(v.Type));
  }
  source->Update();
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->ShallowCopy(source->GetOutput());
  return image;
}

} // namespace

//------------------------------------------------------------------------------
int VTKTypeOf(const std::string& type)
{
  const TypeInfo* t = FindType(type);
  if (!t)
  {
    throw SceneError("volume.type: '" + type + "' is not one of " + TypeNames());
  }
  return t->VTKType;
}

//------------------------------------------------------------------------------
SceneDescription ReadSceneFile(const std::string& path)
{
  std::ifstream in(path);
  if (!in)
  {
    throw SceneError("scene file '" + path + "' cannot be read");
  }
  Json document;
  try
  {
    document = Json::parse(in);
  }
  catch (const Json::exception& e)
  {
    // parse_error, and out_of_range for a number beyond double's range
    // (found by the fuzzer: it escaped as an nlohmann exception).
    throw SceneError(path + ": not valid JSON: " + e.what());
  }
  SceneDescription scene;
  scene.Path = path;
  const ObjectReader top(path, "", document);
  scene.Description = top.String("description", "");

  // volume
  {
    const ObjectReader vol = top.Child("volume");
    VolumeDescription& v = scene.Volume;
    v.Format = vol.String("format", "");
    if (v.Format != "marschner-lobb" || vol.Has("file"))
    {
      const std::string file = vol.String("file");
      const fs::path resolved = fs::path(file).is_absolute()
        ? fs::path(file)
        : fs::absolute(path).parent_path() / fs::path(file);
      v.File = resolved.lexically_normal().string();
      if (v.Format.empty())
      {
        v.Format = FormatFromExtension(file);
        if (v.Format.empty())
        {
          vol.Fail(vol.Name("format"), "missing, and the extension of '" + file + "' names none");
        }
      }
    }
    if (std::find(std::begin(Formats), std::end(Formats), v.Format) == std::end(Formats))
    {
      vol.Fail(vol.Name("format"),
        "'" + v.Format +
          "' is not one of zfp, raw, vtk, vti, mhd, nrrd, nifti, inv3, "
          "marschner-lobb");
    }
    const bool headerless = v.Format == "raw" || v.Format == "zfp";
    if (headerless || vol.Has("type"))
    {
      v.Type = vol.String("type");
      if (!FindType(v.Type))
      {
        vol.Fail(vol.Name("type"), "'" + v.Type + "' is not one of " + TypeNames());
      }
    }
    if (headerless || v.Format == "marschner-lobb" || vol.Has("dims"))
    {
      v.Dims = vol.Integers<3>("dims", 1, MaxDimension);
    }
    if (v.Format == "zfp")
    {
      v.ZfpPrecision = static_cast<int>(vol.Integer("zfp_precision"));
      if (v.ZfpPrecision < 1 || v.ZfpPrecision > MaxZfpPrecision)
      {
        vol.Fail(vol.Name("zfp_precision"), "expected an integer in [1, 64]");
      }
    }
    if (v.Format == "raw")
    {
      const std::string order = vol.String("byte_order", "little");
      if (order != "little" && order != "big")
      {
        vol.Fail(vol.Name("byte_order"), "expected \"little\" or \"big\"");
      }
      v.LittleEndian = order == "little";
      v.HeaderBytes = vol.Has("header_bytes") ? vol.Integer("header_bytes") : 0;
      if (v.HeaderBytes < 0)
      {
        vol.Fail(vol.Name("header_bytes"), "expected an integer >= 0");
      }
    }
    if (vol.Has("origin"))
    {
      v.Origin = vol.Numbers<3>("origin");
    }
    if (vol.Has("spacing"))
    {
      v.Spacing = vol.Numbers<3>("spacing");
      for (double s : *v.Spacing)
      {
        if (!(s > 0.0))
        {
          vol.Fail(vol.Name("spacing"), "every spacing must be > 0");
        }
      }
    }
    vol.RejectUnknownKeys();
  }

  if (top.Has("image_size"))
  {
    const std::array<int, 2> size = top.Integers<2>("image_size", 1, 16384);
    scene.ImageSize = size;
  }

  // camera
  {
    const ObjectReader cam = top.Child("camera");
    CameraDescription& c = scene.Camera;
    c.Position = cam.Numbers<3>("position");
    c.FocalPoint = cam.Numbers<3>("focal_point");
    c.ViewUp = cam.Numbers<3>("view_up");
    c.ViewAngle = cam.Number("view_angle", c.ViewAngle);
    c.ParallelProjection = cam.Boolean("parallel_projection", false);
    c.ParallelScale = cam.Number("parallel_scale", c.ParallelScale);
    c.ClippingRange = cam.Numbers<2>("clipping_range");
    if (!(c.ClippingRange[0] > 0.0 && c.ClippingRange[1] > c.ClippingRange[0]))
    {
      cam.Fail(cam.Name("clipping_range"), "expected 0 < near < far");
    }
    if (!(c.ViewAngle > 0.0 && c.ViewAngle < 180.0))
    {
      cam.Fail(cam.Name("view_angle"), "expected degrees in (0, 180)");
    }
    if (!(c.ParallelScale > 0.0))
    {
      cam.Fail(cam.Name("parallel_scale"), "expected a number > 0");
    }
    if (c.Position == c.FocalPoint)
    {
      cam.Fail(cam.Name("position"), "equals camera.focal_point: no view direction");
    }
    cam.RejectUnknownKeys();
  }

  // transfer_function
  {
    const ObjectReader tfr = top.Child("transfer_function");
    TransferFunctionDescription& tf = scene.TransferFunction;
    tf.ScalarOpacityUnitDistance = tfr.Number("scalar_opacity_unit_distance", 1.0);
    if (!(tf.ScalarOpacityUnitDistance > 0.0))
    {
      tfr.Fail(tfr.Name("scalar_opacity_unit_distance"), "expected a number > 0");
    }
    auto points = [&tfr](const std::string& key, auto& out, double lo, double hi)
    {
      using Point = typename std::decay_t<decltype(out)>::value_type;
      const Json& list = tfr.Get(key);
      if (!list.is_array() || list.empty())
      {
        tfr.Fail(tfr.Name(key), "expected a non-empty array of points");
      }
      for (std::size_t i = 0; i < list.size(); ++i)
      {
        const std::string name = tfr.Name(key) + "[" + std::to_string(i) + "]";
        const Point p = tfr.NumbersOf<std::tuple_size<Point>::value>(list[i], name);
        for (std::size_t c = 1; c < p.size(); ++c)
        {
          if (!(p[c] >= lo && p[c] <= hi))
          {
            tfr.Fail(name, "values after the scalar must lie in [0, 1]");
          }
        }
        if (!out.empty() && !(p[0] > out.back()[0]))
        {
          tfr.Fail(name, "scalars must increase from point to point");
        }
        out.push_back(p);
      }
    };
    points("opacity_points", tf.OpacityPoints, 0.0, 1.0);
    points("color_points", tf.ColorPoints, 0.0, 1.0);
    tf.Shade = tfr.Boolean("shade", false);
    auto coefficient = [&tfr](const char* key, double fallback, double largest)
    {
      const double v = tfr.Number(key, fallback);
      if (!(v >= 0.0 && v <= largest))
      {
        tfr.Fail(tfr.Name(key),
          "expected a number in [0, " + std::to_string(static_cast<int>(largest)) + "]");
      }
      return v;
    };
    tf.Ambient = coefficient("ambient", tf.Ambient, 1.0);
    tf.Diffuse = coefficient("diffuse", tf.Diffuse, 1.0);
    tf.Specular = coefficient("specular", tf.Specular, 1.0);
    tf.SpecularPower = coefficient("specular_power", tf.SpecularPower, 128.0);
    if (tfr.Has("gradient_opacity_points"))
    {
      points("gradient_opacity_points", tf.GradientOpacityPoints, 0.0, 1.0);
      if (tf.GradientOpacityPoints.front()[0] < 0.0)
      {
        tfr.Fail(
          tfr.Name("gradient_opacity_points") + "[0]", "gradient magnitudes cannot be negative");
      }
    }
    tfr.RejectUnknownKeys();
  }

  if (top.Has("background"))
  {
    scene.Background = top.Numbers<3>("background");
    for (double b : scene.Background)
    {
      if (!(b >= 0.0 && b <= 1.0))
      {
        top.Fail("background", "expected three numbers in [0, 1]");
      }
    }
  }
  top.RejectUnknownKeys();
  return scene;
}

//------------------------------------------------------------------------------
vtkSmartPointer<vtkImageData> ReadVolume(const VolumeDescription& v, const int* piece)
{
  vtkSmartPointer<vtkImageData> image;
  const TypeInfo* type = v.Type.empty() ? nullptr : FindType(v.Type);
  CheckDescription(v, type);
  // raw and zfp read the piece's slices; the rest read whole and cut below.
  bool cut = false;
  if (piece && v.Dims)
  {
    const std::array<int, 3>& d = *v.Dims;
    if (!(0 <= piece[0] && piece[0] <= piece[1] && piece[1] < d[0] && 0 <= piece[2] &&
          piece[2] <= piece[3] && piece[3] < d[1] && 0 <= piece[4] && piece[4] <= piece[5] &&
          piece[5] < d[2]))
    {
      throw SceneError("the piece to read is outside volume.dims");
    }
  }
  if (v.Format == "raw")
  {
    image = ReadRaw(v, *type, piece);
  }
  else if (v.Format == "zfp")
  {
    image = ReadZfp(v, *type, piece);
  }
  else if (v.Format == "inv3")
  {
    image = ReadInv3(v);
  }
  else if (v.Format == "marschner-lobb")
  {
    image = ReadMarschnerLobb(v);
  }
  else if (v.Format == "vtk")
  {
    // Structured points itself, not vtkDataSetReader: that one reads
    // through an inner reader whose warnings it does not pass on.
    vtkNew<vtkStructuredPointsReader> reader;
    image = RunReader(reader.GetPointer(), v.File);
  }
  else if (v.Format == "vti")
  {
    vtkNew<PieceExtentsXMLImageReader> reader;
    image = RunReader(reader.GetPointer(), v.File);
    CheckXMLImagePieces(v.File, reader, image);
  }
  else if (v.Format == "mhd")
  {
    vtkNew<vtkMetaImageReader> reader;
    image = RunReader(reader.GetPointer(), v.File);
    CheckMetaImageData(v.File, image);
  }
  else if (v.Format == "nrrd")
  {
    vtkNew<vtkNrrdReader> reader;
    image = RunReader(reader.GetPointer(), v.File);
  }
  else if (v.Format == "nifti")
  {
    vtkNew<vtkNIFTIImageReader> reader;
    image = RunReader(reader.GetPointer(), v.File);
  }
  else
  {
    throw SceneError("volume.format: '" + v.Format + "' is not supported");
  }

  vtkDataArray* scalars = image->GetPointData()->GetScalars();
  if (!scalars)
  {
    FailVolume(v.File, "holds no point scalars");
  }
  if (scalars->GetNumberOfComponents() != 1)
  {
    FailVolume(v.File,
      "holds " + std::to_string(scalars->GetNumberOfComponents()) +
        "-component scalars; the renderer takes one component");
  }
  cut = piece && v.Format != "raw" && v.Format != "zfp";
  int dims[3];
  image->GetDimensions(dims);
  if (piece && !cut)
  {
    // The slices read; the whole volume's dims were checked against the file.
    dims[2] = v.Dims ? (*v.Dims)[2] : dims[2];
  }
  if (v.Dims && ((*v.Dims)[0] != dims[0] || (*v.Dims)[1] != dims[1] || (*v.Dims)[2] != dims[2]))
  {
    FailVolume(v.File,
      "is " + std::to_string(dims[0]) + " x " + std::to_string(dims[1]) + " x " +
        std::to_string(dims[2]) + ", not the volume.dims of the scene");
  }
  if (type && scalars->GetDataType() != type->VTKType)
  {
    FailVolume(v.File,
      std::string("holds ") + scalars->GetDataTypeAsString() + " scalars, not the volume.type " +
        v.Type + " of the scene");
  }
  if (v.Origin)
  {
    image->SetOrigin(v.Origin->data());
  }
  if (v.Spacing)
  {
    image->SetSpacing(v.Spacing->data());
  }
  if (piece)
  {
    int whole[6];
    image->GetExtent(whole);
    const bool isPiece = whole[0] == piece[0] && whole[1] == piece[1] && whole[2] == piece[2] &&
      whole[3] == piece[3] && whole[4] == piece[4] && whole[5] == piece[5];
    if (!isPiece)
    {
      // Read whole (or a slab wider than the piece in x or y): cut it. The
      // extent keeps the piece's place in the whole volume.
      if (whole[0] != 0 || whole[2] != 0 || (!cut && whole[4] != piece[4]))
      {
        image->SetExtent(0, dims[0] - 1, 0, dims[1] - 1, 0, dims[2] - 1);
      }
      vtkNew<vtkExtractVOI> extract;
      extract->SetInputData(image);
      extract->SetVOI(const_cast<int*>(piece));
      extract->Update();
      auto out = vtkSmartPointer<vtkImageData>::New();
      out->ShallowCopy(extract->GetOutput());
      image = out;
    }
  }
  return image;
}

//------------------------------------------------------------------------------
bool ZSlabPiece(const int whole[6], int piece, int pieces, int out[6])
{
  vtkNew<vtkExtentTranslator> split;
  split->SetWholeExtent(const_cast<int*>(whole));
  split->SetNumberOfPieces(pieces);
  split->SetPiece(piece);
  split->SetGhostLevel(0);
  split->SetSplitModeToZSlab();
  split->PieceToExtent();
  int mine[6];
  split->GetExtent(mine);
  if (mine[0] > mine[1] || mine[2] > mine[3] || mine[4] >= mine[5])
  {
    return false;
  }
  std::copy(mine, mine + 6, out);
  return true;
}

//------------------------------------------------------------------------------
vtkSmartPointer<vtkVolumeProperty> MakeVolumeProperty(const TransferFunctionDescription& tf)
{
  vtkNew<vtkPiecewiseFunction> opacity;
  for (const auto& p : tf.OpacityPoints)
  {
    opacity->AddPoint(p[0], p[1]);
  }
  vtkNew<vtkColorTransferFunction> color;
  color->SetColorSpaceToRGB();
  for (const auto& p : tf.ColorPoints)
  {
    color->AddRGBPoint(p[0], p[1], p[2], p[3]);
  }
  // Clamped outside the points, as SCENES.md says (VTK's default too).
  opacity->ClampingOn();
  color->ClampingOn();
  auto property = vtkSmartPointer<vtkVolumeProperty>::New();
  property->SetColor(color);
  property->SetScalarOpacity(opacity);
  property->SetScalarOpacityUnitDistance(tf.ScalarOpacityUnitDistance);
  property->SetInterpolationTypeToLinear();
  property->SetShade(tf.Shade ? 1 : 0);
  property->SetAmbient(tf.Ambient);
  property->SetDiffuse(tf.Diffuse);
  property->SetSpecular(tf.Specular);
  property->SetSpecularPower(tf.SpecularPower);
  if (!tf.GradientOpacityPoints.empty())
  {
    vtkNew<vtkPiecewiseFunction> gradientOpacity;
    for (const auto& p : tf.GradientOpacityPoints)
    {
      gradientOpacity->AddPoint(p[0], p[1]);
    }
    gradientOpacity->ClampingOn();
    property->SetGradientOpacity(gradientOpacity);
  }
  return property;
}

//------------------------------------------------------------------------------
void ApplyCamera(const CameraDescription& c, vtkCamera* camera)
{
  camera->SetPosition(c.Position.data());
  camera->SetFocalPoint(c.FocalPoint.data());
  camera->SetViewUp(c.ViewUp.data());
  camera->SetViewAngle(c.ViewAngle);
  camera->SetParallelProjection(c.ParallelProjection);
  camera->SetParallelScale(c.ParallelScale);
  camera->SetClippingRange(c.ClippingRange[0], c.ClippingRange[1]);
}

} // namespace apvScenes
