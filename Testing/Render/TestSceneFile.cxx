// Scene files (SceneFile.h): every volume format reads the same values and
// geometry, the committed scenes parse, and every bad input of SCENES.md's
// list gets an error that names the key or the path.
#include "SceneFile.h"
#include "Scenes.h"
#include "TestUtilities.h"

#include "vtkCamera.h"
#include "vtkDataArray.h"
#include "vtkFloatArray.h"
#include "vtkMetaImageWriter.h"
#include "vtkNIFTIImageWriter.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkShortArray.h"
#include "vtkStructuredPointsWriter.h"
#include "vtkVolumeProperty.h"
#include "vtkXMLImageDataWriter.h"

#include <zfp.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <vector>

namespace
{
int failures = 0;

void Check(bool ok, const std::string& what)
{
  if (!ok)
  {
    std::cerr << "FAILED: " << what << "\n";
    ++failures;
  }
}

// An 11 x 4 x 3 int16 volume with distinct values, spacing (0.5, 1, 2).
// (VTK's NRRD reader takes a first axis of 9 points or fewer for vector
// components, see the nrrd-components case below.)
constexpr int NX = 11, NY = 4, NZ = 3;
short ValueAt(int i, int j, int k)
{
  return static_cast<short>(100 * k + 10 * j + i - 7);
}

vtkSmartPointer<vtkImageData> MakeVolume()
{
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(NX, NY, NZ);
  image->SetSpacing(0.5, 1.0, 2.0);
  vtkNew<vtkShortArray> values;
  values->SetName("values");
  values->SetNumberOfTuples(NX * NY * NZ);
  for (int k = 0; k < NZ; ++k)
    for (int j = 0; j < NY; ++j)
      for (int i = 0; i < NX; ++i)
        values->SetValue(i + NX * (j + NY * k), ValueAt(i, j, k));
  image->GetPointData()->SetScalars(values);
  return image;
}

bool SameVolume(vtkImageData* image, const std::string& format, bool checkSpacing = true)
{
  int dims[3];
  image->GetDimensions(dims);
  if (dims[0] != NX || dims[1] != NY || dims[2] != NZ)
  {
    std::cerr << format << ": dims " << dims[0] << " " << dims[1] << " " << dims[2] << "\n";
    return false;
  }
  double spacing[3];
  image->GetSpacing(spacing);
  if (checkSpacing && (spacing[0] != 0.5 || spacing[1] != 1.0 || spacing[2] != 2.0))
  {
    std::cerr << format << ": spacing " << spacing[0] << " " << spacing[1] << " " << spacing[2]
              << "\n";
    return false;
  }
  vtkDataArray* a = image->GetPointData()->GetScalars();
  for (int k = 0; k < NZ; ++k)
    for (int j = 0; j < NY; ++j)
      for (int i = 0; i < NX; ++i)
        if (a->GetTuple1(i + NX * (j + NY * k)) != ValueAt(i, j, k))
        {
          std::cerr << format << ": value at " << i << " " << j << " " << k << " is "
                    << a->GetTuple1(i + NX * (j + NY * k)) << "\n";
          return false;
        }
  return true;
}

/// `text` with its first `from` replaced by `to` (which must be there).
std::string Replace(std::string text, const std::string& from, const std::string& to)
{
  const std::size_t at = text.find(from);
  if (at == std::string::npos)
  {
    std::cerr << "test setup: '" << from << "' not in the scene text\n";
    std::abort();
  }
  return text.replace(at, from.size(), to);
}

std::string Write(const std::string& path, const std::string& text)
{
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

/// A scene file around `volume` (a JSON object's text), otherwise valid.
std::string SceneText(const std::string& volume, const std::string& extra = "")
{
  return "{\"volume\": " + volume +
    ", \"image_size\": [64, 48],"
    " \"camera\": {\"position\": [1, 2, 30], \"focal_point\": [1, 2, 2], \"view_up\": [0, 1, 0],"
    " \"view_angle\": 30, \"clipping_range\": [1, 100]},"
    " \"transfer_function\": {\"opacity_points\": [[0, 0], [300, 0.5]],"
    " \"color_points\": [[0, 0, 0, 1], [300, 1, 1, 1]]}" +
    extra + "}";
}

/// Reads the scene file and its volume; returns the error text, or "" on success.
std::string LoadError(const std::string& path, vtkSmartPointer<vtkImageData>* image = nullptr)
{
  try
  {
    const apvScenes::SceneDescription scene = apvScenes::ReadSceneFile(path);
    vtkSmartPointer<vtkImageData> read = apvScenes::ReadVolume(scene.Volume);
    if (image)
    {
      *image = read;
    }
  }
  catch (const apvScenes::SceneError& e)
  {
    return e.what();
  }
  return "";
}

void ExpectError(const std::string& name, const std::string& sceneText,
  const std::vector<std::string>& mustContain, const std::string& dir)
{
  const std::string path = Write(dir + "/bad-" + name + ".json", sceneText);
  const std::string error = LoadError(path);
  bool ok = !error.empty();
  for (const std::string& s : mustContain)
  {
    ok = ok && error.find(s) != std::string::npos;
  }
  Check(ok,
    "bad input '" + name + "' gives an error naming " + mustContain.front() + " (got '" + error +
      "')");
  if (ok)
  {
    std::cout << "error for " << name << ": " << error << "\n";
  }
}
}

int TestSceneFile(int argc, char* argv[])
{
  const std::string temp = apvTest::ArgumentAfter(argc, argv, "-T", ".") + "/scenefile";
  std::filesystem::create_directories(temp);
  const std::string data = apvTest::DataRoot(argc, argv);
  vtkSmartPointer<vtkImageData> volume = MakeVolume();
  const short* values = static_cast<short*>(volume->GetScalarPointer());
  const std::size_t bytes = sizeof(short) * NX * NY * NZ;

  // raw, little and big endian, with a header.
  {
    std::string little(reinterpret_cast<const char*>(values), bytes);
    std::string big = little;
    for (std::size_t i = 0; i + 1 < big.size(); i += 2)
      std::swap(big[i], big[i + 1]);
    Write(temp + "/v.raw", little);
    Write(temp + "/v-big.raw", "HEADER" + big);
    const std::string geometry =
      ", \"type\": \"int16\", \"dims\": [11, 4, 3], \"spacing\": [0.5, 1, 2]";
    vtkSmartPointer<vtkImageData> image;
    Check(LoadError(Write(temp + "/raw.json", SceneText("{\"file\": \"v.raw\"" + geometry + "}")),
            &image) == "" &&
        SameVolume(image, "raw"),
      "raw reads back");
    Check(LoadError(Write(temp + "/raw-big.json",
                      SceneText("{\"file\": \"v-big.raw\", \"format\": \"raw\", \"byte_order\": "
                                "\"big\", \"header_bytes\": 6" +
                        geometry + "}")),
            &image) == "" &&
        SameVolume(image, "raw big-endian"),
      "big-endian raw with a header reads back");
  }

  // VTK's writers: legacy, XML inline binary, MetaImage, NIfTI.
  {
    vtkNew<vtkStructuredPointsWriter> legacy;
    legacy->SetInputData(volume);
    legacy->SetFileName((temp + "/v.vtk").c_str());
    legacy->SetFileTypeToBinary();
    legacy->Write();
    vtkNew<vtkXMLImageDataWriter> xml;
    xml->SetInputData(volume);
    xml->SetDataModeToBinary(); // inline: Debian's VTK cannot read appended data
    xml->SetFileName((temp + "/v.vti").c_str());
    xml->Write();
    vtkNew<vtkMetaImageWriter> meta;
    meta->SetInputData(volume);
    meta->SetFileName((temp + "/v.mhd").c_str());
    meta->SetCompression(false);
    meta->Write();
    vtkNew<vtkNIFTIImageWriter> nifti;
    nifti->SetInputData(volume);
    nifti->SetFileName((temp + "/v.nii.gz").c_str());
    nifti->Write();
    // NRRD has no VTK writer: a detached-free header and raw data.
    Write(temp + "/v.nrrd",
      "NRRD0004\ntype: int16\ndimension: 3\nsizes: 11 4 3\nspacings: 0.5 1 2\nendian: "
      "little\nencoding: raw\n\n" +
        std::string(reinterpret_cast<const char*>(values), bytes));
    for (const char* file : { "v.vtk", "v.vti", "v.mhd", "v.nii.gz", "v.nrrd" })
    {
      vtkSmartPointer<vtkImageData> image;
      const std::string error = LoadError(
        Write(temp + "/" + file + ".json", SceneText(std::string("{\"file\": \"") + file + "\"}")),
        &image);
      Check(error == "" && SameVolume(image, file), std::string(file) + " reads back: " + error);
    }
    // Damaged files of each of VTK's formats: an error naming the file,
    // never a volume with what happened to be in memory. VTK's readers
    // report a short file as a warning, some of them (the legacy and NRRD
    // readers' read loops) as a generic one, and MetaImage's not at all.
    vtkNew<vtkMetaImageWriter> local;
    local->SetInputData(volume);
    local->SetFileName((temp + "/v.mha").c_str()); // the data after the header (LOCAL)
    local->SetCompression(false);
    local->Write();
    auto contents = [&](const std::string& file)
    {
      std::ifstream in(temp + "/" + file, std::ios::binary);
      return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    };
    struct Damage
    {
      std::string Name;     // the damaged file written
      std::string Contents; // its bytes
    };
    std::vector<Damage> damaged;
    for (const char* file : { "v.vtk", "v.vti", "v.mha", "v.nii.gz", "v.nrrd" })
    {
      const std::string whole = contents(file);
      const std::string ext = std::string(file).substr(1);
      damaged.push_back({ "half" + ext, whole.substr(0, whole.size() / 2) });
      damaged.push_back({ "garbage" + ext, std::string(whole.size(), '\x5a') });
      if (std::string(file) != "v.nii.gz") // see below
      {
        damaged.push_back({ "short" + ext, whole.substr(0, whole.size() - 7) });
      }
    }
    damaged.push_back(
      { "dims.vtk", Replace(contents("v.vtk"), "DIMENSIONS 11 4 3", "DIMENSIONS 11 4 9") });
    damaged.push_back({ "dims.vti",
      Replace(contents("v.vti"), "WholeExtent=\"0 10 0 3 0 2\"", "WholeExtent=\"0 10 0 3 0 8\"") });
    // A piece that claims more than its WholeExtent.
    damaged.push_back({ "piece.vti",
      Replace(
        contents("v.vti"), "<Piece Extent=\"0 10 0 3 0 2\"", "<Piece Extent=\"0 10 0 3 0 8\"") });
    damaged.push_back(
      { "dims.nrrd", Replace(contents("v.nrrd"), "sizes: 11 4 3", "sizes: 11 4 9") });
    damaged.push_back(
      { "dims.mhd", Replace(contents("v.mhd"), "DimSize = 11 4 3", "DimSize = 11 4 9") });
    // The raw file a MetaImage header names, cut short.
    const std::string raw = contents("v.raw");
    Write(temp + "/short-data.raw", raw.substr(0, raw.size() - 2));
    damaged.push_back({ "short-data.mhd",
      Replace(contents("v.mhd"), "ElementDataFile = v.raw", "ElementDataFile = short-data.raw") });
    for (const Damage& d : damaged)
    {
      Write(temp + "/" + d.Name, d.Contents);
      // .mha is MetaImage with its data after the header; SCENES.md names
      // no extension for it, so the format is given.
      const bool mha = d.Name.size() > 4 && d.Name.substr(d.Name.size() - 4) == ".mha";
      ExpectError("damaged-" + d.Name,
        SceneText("{\"file\": \"" + d.Name + "\"" + (mha ? ", \"format\": \"mhd\"" : "") + "}"),
        { d.Name }, temp);
    }
    {
      // A gzip stream that lacks only its trailer (checksum and length)
      // still holds every value: it reads the same volume, or fails naming
      // the file.
      const std::string whole = contents("v.nii.gz");
      Write(temp + "/no-trailer.nii.gz", whole.substr(0, whole.size() - 7));
      vtkSmartPointer<vtkImageData> image;
      const std::string error = LoadError(
        Write(temp + "/no-trailer.json", SceneText("{\"file\": \"no-trailer.nii.gz\"}")), &image);
      Check((error.empty() && SameVolume(image, "no-trailer.nii.gz")) ||
          error.find("no-trailer.nii.gz") != std::string::npos,
        "a gzip'd NIfTI without its trailer reads the same volume or fails naming the file: " +
          error);
    }

    // Overrides of the file's own geometry, and a type check.
    vtkSmartPointer<vtkImageData> image;
    Check(LoadError(Write(temp + "/override.json",
                      SceneText("{\"file\": \"v.vti\", \"type\": \"int16\", \"origin\": [1, 2, 3],"
                                " \"spacing\": [3, 3, 3]}")),
            &image) == "" &&
        image->GetOrigin()[2] == 3.0 && image->GetSpacing()[0] == 3.0,
      "origin and spacing override the file's");
  }

  // zfp: a stream written by the library reads back within its precision;
  // the shared engine preview decodes at its size.
  {
    std::vector<float> field(NX * NY * NZ);
    for (std::size_t i = 0; i < field.size(); ++i)
      field[i] = static_cast<float>(values[i]);
    zfp_field* f = zfp_field_3d(field.data(), zfp_type_float, NX, NY, NZ);
    zfp_stream* z = zfp_stream_open(nullptr);
    zfp_stream_set_precision(z, 24);
    std::vector<unsigned char> buffer(zfp_stream_maximum_size(z, f));
    bitstream* s = stream_open(buffer.data(), buffer.size());
    zfp_stream_set_bit_stream(z, s);
    const std::size_t size = zfp_compress(z, f);
    stream_close(s);
    zfp_stream_close(z);
    zfp_field_free(f);
    Write(temp + "/v.zfp", std::string(reinterpret_cast<char*>(buffer.data()), size));
    vtkSmartPointer<vtkImageData> image;
    const std::string zfpVolume =
      "{\"file\": \"v.zfp\", \"type\": \"float32\", \"dims\": [11, 4, 3],"
      " \"zfp_precision\": 24, \"spacing\": [0.5, 1, 2]}";
    const std::string error = LoadError(Write(temp + "/zfp.json", SceneText(zfpVolume)), &image);
    bool close = error.empty();
    for (vtkIdType i = 0; close && i < NX * NY * NZ; ++i)
      close = std::abs(image->GetPointData()->GetScalars()->GetTuple1(i) - values[i]) < 0.05;
    Check(close, "zfp reads back within its precision: " + error);
    ExpectError("zfp-dims",
      SceneText("{\"file\": \"" + temp +
        "/v.zfp\", \"type\": \"float32\", \"dims\": [50, 40, 30], \"zfp_precision\": 24}"),
      { "v.zfp", "dims" }, temp);

    const std::string engine = data + "open-scivis/engine_256x256x128_float8.zfp";
    if (std::filesystem::exists(engine))
    {
      const std::string error2 = LoadError(Write(temp + "/engine.json",
                                             SceneText("{\"file\": \"" + engine +
                                               "\", \"type\": \"float32\", \"dims\": [256, 256, "
                                               "128], \"zfp_precision\": 8}")),
        &image);
      double range[2] = { 0, 0 };
      if (error2.empty())
        image->GetPointData()->GetScalars()->GetRange(range);
      Check(error2.empty() && range[0] > -50 && range[0] < 0 && range[1] > 250 && range[1] < 300,
        "the engine preview decodes to about -28..290: " + error2);
      ExpectError("zfp-wrong-dims",
        SceneText("{\"file\": \"" + engine +
          "\", \"type\": \"float32\", \"dims\": [256, 256, 64], \"zfp_precision\": 8}"),
        { "engine_256x256x128_float8.zfp", "do not match" }, temp);
    }
  }

  // The generated Marschner-Lobb signal needs no file.
  {
    vtkSmartPointer<vtkImageData> image;
    Check(LoadError(Write(temp + "/ml.json",
                      SceneText("{\"format\": \"marschner-lobb\", \"dims\": [9, 8, 7]}")),
            &image) == "" &&
        image->GetNumberOfPoints() == 9 * 8 * 7,
      "a marschner-lobb volume of the given dims");
  }

  // The committed scenes all parse; their camera and image size are used.
  const std::string scenes = apvTest::ArgumentAfter(argc, argv, "--scenes", "");
  if (!scenes.empty())
  {
    int count = 0;
    for (const auto& entry : std::filesystem::directory_iterator(scenes))
    {
      if (entry.path().extension() != ".json")
        continue;
      try
      {
        const apvScenes::SceneDescription s = apvScenes::ReadSceneFile(entry.path().string());
        Check(s.ImageSize[0] > 0 && !s.TransferFunction.OpacityPoints.empty(),
          entry.path().string() + " has an image size and opacity");
        ++count;
      }
      catch (const std::exception& e)
      {
        Check(false, entry.path().string() + ": " + e.what());
      }
    }
    Check(count >= 5, "at least five committed scene files");
    apvScenes::Scene scene = apvScenes::LoadSceneFile(scenes + "/cranium.json");
    vtkNew<vtkRenderer> renderer;
    apvScenes::PlaceCamera(scene, renderer);
    double range[2];
    renderer->GetActiveCamera()->GetClippingRange(range);
    Check(range[0] == scene.File->Camera.ClippingRange[0] &&
        range[1] == scene.File->Camera.ClippingRange[1],
      "the scene's clipping range is the camera's");
    int dims[3];
    scene.Image->GetDimensions(dims);
    Check(dims[0] == 256 && dims[1] == 256 && dims[2] == 108 &&
        std::abs(scene.Image->GetSpacing()[2] - 1.5) < 1e-12,
      "the InVesalius project gives 256 x 256 x 108 at 1.5 mm");
  }

  // Bad input: the errors SCENES.md lists, each naming the key or the path.
  const std::string raw = "{\"file\": \"v.raw\", \"type\": \"int16\", \"dims\": [11, 4, 3]";
  ExpectError("missing-camera",
    "{\"volume\": " + raw +
      "}, \"transfer_function\": {\"opacity_points\": [[0, 0]], "
      "\"color_points\": [[0, 0, 0, 0]]}}",
    { "camera", "missing key" }, temp);
  ExpectError("missing-dims", SceneText("{\"file\": \"v.raw\", \"type\": \"int16\"}"),
    { "volume.dims", "missing" }, temp);
  ExpectError("wrong-type-position",
    Replace(SceneText(raw + "}"), "\"position\": [1, 2, 30]", "\"position\": \"far\""),
    { "camera.position", "array of 3" }, temp);
  ExpectError("unknown-type",
    SceneText("{\"file\": \"v.raw\", \"type\": \"int12\", \"dims\": [11, 4, 3]}"),
    { "volume.type", "int12" }, temp);
  ExpectError("raw-size",
    SceneText("{\"file\": \"v.raw\", \"type\": \"int32\", \"dims\": [11, 4, 3]}"),
    { "v.raw", "bytes" }, temp);
  ExpectError("missing-file", SceneText("{\"file\": \"nowhere.nrrd\"}"), { "nowhere.nrrd" }, temp);
  ExpectError("not-json", "{\"volume\": ", { "bad-not-json.json", "JSON" }, temp);
  ExpectError(
    "typo", SceneText(raw + ", \"orign\": [0, 0, 0]}"), { "volume.orign", "unknown key" }, temp);
  // Lighting and gradient opacity: vtkVolumeProperty's meaning and
  // defaults; bad values are named.
  {
    const std::string path = Write(temp + "/shaded.json",
      Replace(SceneText(raw + "}"), "\"opacity_points\"",
        "\"shade\": true, \"ambient\": 0.25, \"specular_power\": 40, "
        "\"gradient_opacity_points\": [[0, 0], [20, 1]], \"opacity_points\""));
    const apvScenes::SceneDescription shaded = apvScenes::ReadSceneFile(path);
    const vtkSmartPointer<vtkVolumeProperty> p =
      apvScenes::MakeVolumeProperty(shaded.TransferFunction);
    Check(p->GetShade(0) == 1 && p->GetAmbient(0) == 0.25 && p->GetDiffuse(0) == 0.7 &&
        p->GetSpecular(0) == 0.2 && p->GetSpecularPower(0) == 40.0,
      "the lighting keys, and VTK's defaults for those missing");
    Check(p->HasGradientOpacity(0) && p->GetGradientOpacity(0)->GetValue(10.0) == 0.5,
      "the gradient opacity points");
    const apvScenes::SceneDescription plain =
      apvScenes::ReadSceneFile(Write(temp + "/plain.json", SceneText(raw + "}")));
    const vtkSmartPointer<vtkVolumeProperty> q =
      apvScenes::MakeVolumeProperty(plain.TransferFunction);
    Check(
      q->GetShade(0) == 0 && !q->HasGradientOpacity(0) && !plain.TransferFunction.NeedsGradients(),
      "no lighting and no gradient opacity without the keys");
  }
  ExpectError("shade-type",
    Replace(SceneText(raw + "}"), "\"opacity_points\"", "\"shade\": 1, \"opacity_points\""),
    { "transfer_function.shade", "true or false" }, temp);
  ExpectError("ambient-range",
    Replace(SceneText(raw + "}"), "\"opacity_points\"", "\"ambient\": 2, \"opacity_points\""),
    { "transfer_function.ambient", "[0, 1]" }, temp);
  ExpectError("specular-power-range",
    Replace(
      SceneText(raw + "}"), "\"opacity_points\"", "\"specular_power\": 300, \"opacity_points\""),
    { "transfer_function.specular_power", "[0, 128]" }, temp);
  ExpectError("gradient-opacity-order",
    Replace(SceneText(raw + "}"), "\"opacity_points\"",
      "\"gradient_opacity_points\": [[5, 1], [1, 0]], \"opacity_points\""),
    { "transfer_function.gradient_opacity_points[1]", "increase" }, temp);
  ExpectError("gradient-opacity-negative",
    Replace(SceneText(raw + "}"), "\"opacity_points\"",
      "\"gradient_opacity_points\": [[-1, 0], [1, 1]], \"opacity_points\""),
    { "transfer_function.gradient_opacity_points[0]", "negative" }, temp);
  ExpectError("decreasing-points",
    Replace(SceneText(raw + "}"), "[[0, 0], [300, 0.5]]", "[[300, 0], [0, 0.5]]"),
    { "transfer_function.opacity_points[1]", "increase" }, temp);
  ExpectError("opacity-range", Replace(SceneText(raw + "}"), "[300, 0.5]", "[300, 1.5]"),
    { "transfer_function.opacity_points[1]", "[0, 1]" }, temp);
  ExpectError("dims-vs-file", SceneText("{\"file\": \"v.vti\", \"dims\": [11, 4, 4]}"),
    { "v.vti", "volume.dims" }, temp);
  ExpectError("type-vs-file", SceneText("{\"file\": \"v.mhd\", \"type\": \"float32\"}"),
    { "v.mhd", "float32" }, temp);
  ExpectError("clipping", Replace(SceneText(raw + "}"), "[1, 100]", "[100, 1]"),
    { "camera.clipping_range" }, temp);
  // A NRRD whose first axis is short: VTK reads it as vector components,
  // which the renderer refuses by name rather than rendering the wrong field.
  Write(temp + "/short.nrrd",
    "NRRD0004\ntype: int16\ndimension: 3\nsizes: 5 4 3\nendian: little\nencoding: raw\n\n" +
      std::string(reinterpret_cast<const char*>(values), sizeof(short) * 60));
  ExpectError("nrrd-components", SceneText("{\"file\": \"short.nrrd\"}"),
    { "short.nrrd", "5-component" }, temp);
  ExpectError("no-format", SceneText("{\"file\": \"v.data\"}"), { "volume.format" }, temp);
  {
    // VTK XML with appended data: Debian's reader fails; the error names the file.
    vtkNew<vtkXMLImageDataWriter> xml;
    xml->SetInputData(volume);
    xml->SetDataModeToAppended();
    xml->SetFileName((temp + "/appended.vti").c_str());
    xml->Write();
    const std::string error =
      LoadError(Write(temp + "/appended.json", SceneText("{\"file\": \"appended.vti\"}")));
    vtkSmartPointer<vtkImageData> image;
    // Either it reads correctly, or it fails naming the file: never a wrong volume.
    const std::string again = LoadError(temp + "/appended.json", &image);
    Check((error.empty() && SameVolume(image, "appended vti")) ||
        error.find("appended.vti") != std::string::npos,
      "appended VTK XML reads back or fails naming the file: " + error);
  }

  std::cout << (failures ? "FAILED" : "passed") << ": " << failures << " failures\n";
  return failures ? 1 : 0;
}
