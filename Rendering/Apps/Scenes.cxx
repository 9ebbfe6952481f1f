#include "Scenes.h"

#include "vtkMarschnerLobbSource.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkDataArray.h"
#include "vtkDataSetReader.h"
#include "vtkExtractVOI.h"
#include "vtkFixedPointVolumeRayCastMapper.h"
#include "vtkGPUVolumeRayCastMapper.h"
#include "vtkImageData.h"
#include "vtkImageReader2.h"
#include "vtkLight.h"
#include "vtkNew.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkRenderer.h"
#include "vtkStructuredPoints.h"
#include "vtkVolumeProperty.h"

#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace apvScenes
{
namespace
{
void RequireFile(const std::string& path, const char* what)
{
  std::ifstream f(path, std::ios::binary);
  if (!f)
  {
    throw std::runtime_error(std::string("cannot read the ") + what + " file '" + path + "'");
  }
}

vtkSmartPointer<vtkImageData> ReadRaw(
  const std::string& path, int scalarType, const int dims[3], const double spacing[3])
{
  RequireFile(path, "raw volume");
  vtkNew<vtkImageReader2> reader;
  reader->SetFileName(path.c_str());
  reader->SetFileDimensionality(3);
  reader->SetDataScalarType(scalarType);
  reader->SetDataByteOrderToLittleEndian();
  reader->SetNumberOfScalarComponents(1);
  reader->SetDataExtent(0, dims[0] - 1, 0, dims[1] - 1, 0, dims[2] - 1);
  reader->SetDataSpacing(spacing[0], spacing[1], spacing[2]);
  reader->SetHeaderSize(0);
  reader->Update();
  vtkSmartPointer<vtkImageData> image = reader->GetOutput();
  if (!image || !image->GetPointData()->GetScalars() ||
    image->GetNumberOfPoints() != static_cast<vtkIdType>(dims[0]) * dims[1] * dims[2])
  {
    throw std::runtime_error("could not read '" + path + "' as a raw volume");
  }
  image->GetPointData()->GetScalars()->SetName("values");
  return image;
}

vtkSmartPointer<vtkVolumeProperty> MakeProperty(
  vtkColorTransferFunction* color, vtkPiecewiseFunction* opacity, double unitDistance)
{
  auto property = vtkSmartPointer<vtkVolumeProperty>::New();
  property->SetColor(color);
  property->SetScalarOpacity(opacity);
  property->SetScalarOpacityUnitDistance(unitDistance);
  property->SetInterpolationTypeToLinear();
  property->ShadeOff();
  return property;
}
}

//------------------------------------------------------------------------------
Scene MakeCraniumScene(const std::string& rawFile)
{
  const int dims[3] = { 256, 256, 108 };
  const double spacing[3] = { 0.9570312, 0.9570312, 1.5 };
  Scene scene;
  scene.Name = "cranium";
  scene.Image = ReadRaw(rawFile, VTK_SHORT, dims, spacing);
  vtkNew<vtkColorTransferFunction> color;
  // Skin (around -300..100 HU) faint and warm, bone (from 300 HU) ivory.
  color->AddRGBPoint(-1024, 0.0, 0.0, 0.0);
  color->AddRGBPoint(-500, 0.62, 0.36, 0.18);
  color->AddRGBPoint(0, 0.88, 0.60, 0.48);
  color->AddRGBPoint(300, 0.95, 0.85, 0.70);
  color->AddRGBPoint(1200, 1.0, 1.0, 0.92);
  color->AddRGBPoint(3033, 1.0, 1.0, 1.0);
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(-1024, 0.0);
  opacity->AddPoint(-600, 0.0);
  opacity->AddPoint(-300, 0.006);
  opacity->AddPoint(150, 0.006);
  opacity->AddPoint(350, 0.25);
  opacity->AddPoint(1200, 0.8);
  opacity->AddPoint(3033, 0.9);
  scene.Property = MakeProperty(color, opacity, 1.0);
  scene.ViewFrom[0] = 0.0;
  scene.ViewFrom[1] = -1.0;
  scene.ViewFrom[2] = 0.0;
  scene.ViewUp[0] = 0.0;
  scene.ViewUp[1] = 0.0;
  scene.ViewUp[2] = 1.0;
  scene.Azimuth = 35.0;
  scene.Elevation = 10.0;
  scene.Zoom = 1.4;
  return scene;
}

//------------------------------------------------------------------------------
Scene MakeIronProteinScene(const std::string& vtkFile)
{
  RequireFile(vtkFile, "iron protein");
  vtkNew<vtkDataSetReader> reader;
  reader->SetFileName(vtkFile.c_str());
  reader->Update();
  vtkImageData* image = vtkImageData::SafeDownCast(reader->GetOutput());
  if (!image || !image->GetPointData()->GetScalars())
  {
    throw std::runtime_error("'" + vtkFile + "' holds no image data with scalars");
  }
  Scene scene;
  scene.Name = "ironprot";
  scene.Image = vtkSmartPointer<vtkImageData>::New();
  scene.Image->ShallowCopy(image);
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(0, 0.0, 0.0, 0.0);
  color->AddRGBPoint(64, 1.0, 0.0, 0.0);
  color->AddRGBPoint(128, 0.0, 0.0, 1.0);
  color->AddRGBPoint(192, 0.0, 1.0, 0.0);
  color->AddRGBPoint(255, 0.0, 0.2, 0.0);
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(20, 0.0);
  opacity->AddPoint(255, 0.2);
  scene.Property = MakeProperty(color, opacity, 1.0);
  scene.Azimuth = 20.0;
  scene.Elevation = 15.0;
  return scene;
}

//------------------------------------------------------------------------------
Scene MakeMarschnerLobbScene(int points)
{
  vtkNew<vtkMarschnerLobbSource> source;
  source->SetDimensions(points, points, points);
  source->Update();
  Scene scene;
  scene.Name = "ml";
  scene.Image = vtkSmartPointer<vtkImageData>::New();
  scene.Image->ShallowCopy(source->GetOutput());
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(0.0, 0.1, 0.2, 0.9);
  color->AddRGBPoint(0.5, 0.9, 0.9, 0.9);
  color->AddRGBPoint(1.0, 0.9, 0.3, 0.1);
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(0.0, 0.0);
  opacity->AddPoint(0.45, 0.0);
  opacity->AddPoint(0.55, 0.6);
  opacity->AddPoint(0.7, 0.1);
  opacity->AddPoint(1.0, 0.3);
  scene.Property = MakeProperty(color, opacity, 0.25);
  scene.Azimuth = 30.0;
  scene.Elevation = 25.0;
  return scene;
}

//------------------------------------------------------------------------------
Scene MakeScene(const std::string& name, const std::string& file, int size)
{
  if (name == "cranium")
  {
    return MakeCraniumScene(file);
  }
  if (name == "ironprot")
  {
    return MakeIronProteinScene(file);
  }
  if (name == "ml")
  {
    return MakeMarschnerLobbScene(size);
  }
  throw std::runtime_error("unknown scene '" + name + "' (known: cranium, ironprot, ml)");
}

//------------------------------------------------------------------------------
Scene LoadSceneFile(const std::string& path)
{
  Scene scene;
  scene.File = ReadSceneFile(path);
  scene.Name = std::filesystem::path(path).stem().string();
  scene.Image = ReadVolume(scene.File->Volume);
  scene.Property = MakeVolumeProperty(scene.File->TransferFunction);
  return scene;
}

//------------------------------------------------------------------------------
Scene LoadSceneFile(const std::string& path, int piece, int pieces)
{
  if (pieces <= 1)
  {
    return LoadSceneFile(path);
  }
  Scene scene;
  scene.File = ReadSceneFile(path);
  scene.Name = std::filesystem::path(path).stem().string();
  scene.Property = MakeVolumeProperty(scene.File->TransferFunction);
  const VolumeDescription& v = scene.File->Volume;
  // The whole extent: from the scene file where it gives the dims, else
  // from the volume, read whole.
  vtkSmartPointer<vtkImageData> whole;
  int extent[6];
  if (v.Dims)
  {
    const std::array<int, 3>& d = *v.Dims;
    const int e[6] = { 0, d[0] - 1, 0, d[1] - 1, 0, d[2] - 1 };
    std::copy(e, e + 6, extent);
  }
  else
  {
    whole = ReadVolume(v);
    whole->GetExtent(extent);
  }
  int mine[6];
  if (!ZSlabPiece(extent, piece, pieces, mine))
  {
    // More pieces than slabs of cells: this one holds none.
    scene.Image = vtkSmartPointer<vtkImageData>::New();
    return scene;
  }
  if (whole)
  {
    vtkNew<vtkExtractVOI> cut;
    cut->SetInputData(whole);
    cut->SetVOI(mine);
    cut->Update();
    scene.Image = vtkSmartPointer<vtkImageData>::New();
    scene.Image->ShallowCopy(cut->GetOutput());
  }
  else
  {
    scene.Image = ReadVolume(v, mine);
  }
  return scene;
}

//------------------------------------------------------------------------------
void PlaceCamera(const Scene& scene, vtkRenderer* renderer)
{
  // The scene's light: a headlight, white in all three colours. VTK's
  // automatic one has a black ambient colour, with which the ambient
  // coefficient of a lit volume would do nothing for VTK's CPU ray caster
  // and for ours (its GPU ray caster ignores the colour of a lone
  // headlight); so every renderer of a scene sees the same light.
  renderer->AutomaticLightCreationOff();
  renderer->RemoveAllLights();
  vtkNew<vtkLight> light;
  light->SetLightTypeToHeadlight();
  light->SetAmbientColor(1.0, 1.0, 1.0);
  light->SetDiffuseColor(1.0, 1.0, 1.0);
  light->SetSpecularColor(1.0, 1.0, 1.0);
  renderer->AddLight(light);
  vtkCamera* camera = renderer->GetActiveCamera();
  if (scene.File)
  {
    ApplyCamera(scene.File->Camera, camera);
    const std::array<double, 3>& b = scene.File->Background;
    renderer->SetBackground(b[0], b[1], b[2]);
    return;
  }
  camera->SetFocalPoint(0.0, 0.0, 0.0);
  camera->SetPosition(scene.ViewFrom);
  camera->SetViewUp(scene.ViewUp);
  renderer->ResetCamera(scene.Image->GetBounds());
  camera->Azimuth(scene.Azimuth);
  camera->Elevation(scene.Elevation);
  camera->OrthogonalizeViewUp();
  camera->Zoom(scene.Zoom);
  renderer->ResetCameraClippingRange(scene.Image->GetBounds());
}

//------------------------------------------------------------------------------
void ConfigureFixedPoint(vtkFixedPointVolumeRayCastMapper* mapper, double step, int threads)
{
  mapper->SetAutoAdjustSampleDistances(0);
  mapper->SetSampleDistance(step);
  mapper->SetInteractiveSampleDistance(step);
  mapper->SetImageSampleDistance(1.0);
  if (threads > 0)
  {
    mapper->SetNumberOfThreads(threads);
  }
}

//------------------------------------------------------------------------------
void ConfigureGPU(vtkGPUVolumeRayCastMapper* mapper, double step)
{
  mapper->SetAutoAdjustSampleDistances(0);
  mapper->SetLockSampleDistanceToInputSpacing(0);
  mapper->SetSampleDistance(static_cast<float>(step));
  mapper->SetImageSampleDistance(1.0f);
  mapper->SetUseJittering(0);
}

} // namespace apvScenes
