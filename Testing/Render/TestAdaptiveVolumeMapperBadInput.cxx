// Bad input gets an error that names the problem, never a crash or an image.
#include "TestUtilities.h"
#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkCellData.h"
#include "vtkColorTransferFunction.h"
#include "vtkDoubleArray.h"
#include "vtkFloatArray.h"
#include "vtkMultiBlockDataSet.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkRectilinearGrid.h"
#include "vtkTestErrorObserver.h"
#include "vtkTrivialProducer.h"
#include "vtkUnstructuredGrid.h"
#include "vtkVolumeProperty.h"

#include <cmath>
#include <iostream>
#include <limits>

namespace
{
vtkSmartPointer<vtkImageData> MakeImage(int nx, int ny, int nz, int components, double value)
{
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(nx, ny, nz);
  vtkNew<vtkFloatArray> values;
  values->SetName("values");
  values->SetNumberOfComponents(components);
  values->SetNumberOfTuples(image->GetNumberOfPoints());
  values->Fill(value);
  image->GetPointData()->SetScalars(values);
  return image;
}

/// Renders `image` and checks that the mapper reported an error containing
/// `expected`, and drew nothing. `adjust` may spoil the property; `other`,
/// when given, replaces the image as the mapper's input (through a
/// producer, as a pipeline would connect it), the image only placing the
/// camera. `uniform`: uniform sampling at its default step.
bool ExpectError(vtkImageData* image, const std::string& expected, int tableSize = 256,
  void (*adjust)(vtkVolumeProperty*) = nullptr, vtkDataObject* other = nullptr,
  bool uniform = false)
{
  vtkNew<vtkAdaptivePreintegratedVolumeMapper> mapper;
  if (uniform)
  {
    mapper->SetSamplingMethodToUniform();
  }
  mapper->SetTransferFunctionSize(tableSize);
  mapper->SetDepthSlices(tableSize == 256 ? 64 : 1024);
  vtkNew<vtkTest::ErrorObserver> errors;
  mapper->AddObserver(vtkCommand::ErrorEvent, errors);
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(0.0, 1.0, 1.0, 1.0);
  color->AddRGBPoint(1.0, 1.0, 1.0, 1.0);
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(0.0, 1.0);
  opacity->AddPoint(1.0, 1.0);
  vtkNew<vtkVolumeProperty> property;
  property->SetColor(color);
  property->SetScalarOpacity(opacity);
  if (adjust)
  {
    adjust(property);
  }
  apvScenes::Scene scene;
  scene.Image = image;
  scene.Property = property;
  apvTest::SceneWindow view(scene, mapper, 32, 32);
  vtkNew<vtkTrivialProducer> producer;
  if (other)
  {
    producer->SetOutput(other);
    mapper->SetInputConnection(producer->GetOutputPort());
  }
  view.Window->Render();
  const std::string message = errors->GetErrorMessage();
  if (errors->CheckErrorMessage(expected) != 0)
  {
    std::cerr << "expected an error containing '" << expected << "'\n";
    return false;
  }
  // Nothing drawn: the window shows its black background only, and the
  // mapper holds no image, or a transparent one.
  const vtkSmartPointer<vtkImageData> shown = apvTest::Grab(view.Window);
  vtkDataArray* pixels = shown->GetPointData()->GetScalars();
  for (vtkIdType t = 0; t < pixels->GetNumberOfTuples(); ++t)
  {
    for (int c = 0; c < pixels->GetNumberOfComponents(); ++c)
    {
      if (pixels->GetComponent(t, c) != 0.0)
      {
        std::cerr << "'" << expected << "': the window shows pixel " << t << " drawn\n";
        return false;
      }
    }
  }
  vtkNew<vtkImageData> result;
  if (mapper->GetResultImage(result))
  {
    vtkDataArray* rgba = result->GetPointData()->GetArray("RGBA");
    for (vtkIdType t = 0; rgba && t < rgba->GetNumberOfTuples(); ++t)
    {
      if (rgba->GetComponent(t, 3) != 0.0)
      {
        std::cerr << "'" << expected << "': the mapper's image has opacity at pixel " << t << "\n";
        return false;
      }
    }
  }
  std::cout << "ok: " << message << " (nothing drawn)\n";
  return true;
}
}

int TestAdaptiveVolumeMapperBadInput(int, char*[])
{
  bool ok = true;
  ok &= ExpectError(MakeImage(8, 8, 8, 3, 0.5), "has 3 components");
  ok &= ExpectError(MakeImage(8, 8, 1, 1, 0.5), "at least 2 points along every axis");
  ok &=
    ExpectError(MakeImage(8, 8, 8, 1, std::numeric_limits<double>::quiet_NaN()), "no finite value");

  vtkSmartPointer<vtkImageData> cellOnly = MakeImage(8, 8, 8, 1, 0.5);
  vtkNew<vtkDoubleArray> cells;
  cells->SetName("cells");
  cells->SetNumberOfTuples(cellOnly->GetNumberOfCells());
  cells->Fill(0.5);
  cellOnly->GetPointData()->Initialize();
  cellOnly->GetCellData()->SetScalars(cells);
  ok &= ExpectError(cellOnly, "Cell scalars");

  ok &= ExpectError(MakeImage(8, 8, 8, 1, 0.5), "reduce TransferFunctionSize or DepthSlices", 4096);

  // Finite values near the largest double overflow the interpolation's
  // differences (found by the fuzzer): refused, not rendered as infinities.
  vtkSmartPointer<vtkImageData> huge = MakeImage(8, 8, 8, 1, 0.5);
  vtkNew<vtkDoubleArray> hugeValues;
  hugeValues->SetName("huge");
  hugeValues->SetNumberOfTuples(huge->GetNumberOfPoints());
  hugeValues->Fill(0.5);
  hugeValues->SetValue(17, -std::numeric_limits<double>::max());
  huge->GetPointData()->SetScalars(hugeValues);
  ok &= ExpectError(huge, "overflow the interpolation");

  // Transfer functions that would render a silently wrong image: no points,
  // a NaN or an infinite value, a unit distance that is not positive and
  // finite.
  const auto image = MakeImage(8, 8, 8, 1, 0.5);
  ok &= ExpectError(image, "scalar opacity function has no points", 256,
    [](vtkVolumeProperty* p) { p->GetScalarOpacity()->RemoveAllPoints(); });
  ok &= ExpectError(image, "color transfer function has no points", 256,
    [](vtkVolumeProperty* p) { p->GetRGBTransferFunction()->RemoveAllPoints(); });
  ok &= ExpectError(image, "scalar opacity function is not finite", 256,
    [](vtkVolumeProperty* p)
    { p->GetScalarOpacity()->AddPoint(0.5, std::numeric_limits<double>::quiet_NaN()); });
  ok &= ExpectError(image, "scalar opacity function is not finite", 256,
    [](vtkVolumeProperty* p)
    { p->GetScalarOpacity()->AddPoint(0.25, std::numeric_limits<double>::infinity()); });
  ok &= ExpectError(image, "color function is not finite", 256,
    [](vtkVolumeProperty* p)
    { p->GetRGBTransferFunction()->AddRGBPoint(0.5, std::nan(""), 0.5, 0.5); });
  for (double distance : { 0.0, -1.0, std::numeric_limits<double>::quiet_NaN(),
         std::numeric_limits<double>::infinity() })
  {
    static double chosen;
    chosen = distance;
    ok &= ExpectError(image, "unit distance is", 256,
      [](vtkVolumeProperty* p) { p->SetScalarOpacityUnitDistance(chosen); });
  }

  vtkNew<vtkImageData> noScalars;
  noScalars->SetDimensions(4, 4, 4);
  ok &= ExpectError(noScalars, "no scalars");

  // Uniform sampling at its default step (half the smallest voxel edge) on
  // a grid of spacing 1e-6 : 1 : 1e6 would take 2e12 samples per cell
  // along z: an error that says so before any work, not a frame that never
  // ends.
  {
    vtkSmartPointer<vtkImageData> anisotropic = MakeImage(8, 8, 8, 1, 0.5);
    anisotropic->SetSpacing(1e-6, 1.0, 1e6);
    ok &= ExpectError(anisotropic, "samples along a ray", 256, nullptr, nullptr, true);
  }

  // Grids the mapper does not render: named, with what to do instead;
  // given as data (SetInputData) and through a pipeline connection.
  vtkSmartPointer<vtkImageData> camera = MakeImage(8, 8, 8, 1, 0.5);
  vtkNew<vtkRectilinearGrid> rectilinear;
  rectilinear->SetDimensions(8, 8, 8);
  for (int a = 0; a < 3; ++a)
  {
    vtkNew<vtkDoubleArray> coordinates;
    for (int i = 0; i < 8; ++i)
    {
      coordinates->InsertNextValue(i * (1.0 + 0.1 * i)); // uneven: not an image
    }
    a == 0     ? rectilinear->SetXCoordinates(coordinates)
      : a == 1 ? rectilinear->SetYCoordinates(coordinates)
               : rectilinear->SetZCoordinates(coordinates);
  }
  rectilinear->GetPointData()->SetScalars(camera->GetPointData()->GetScalars());
  ok &= ExpectError(camera, "The input is a vtkRectilinearGrid", 256, nullptr, rectilinear);
  ok &= ExpectError(camera, "resample it to an image first", 256, nullptr, rectilinear);
  vtkNew<vtkUnstructuredGrid> unstructured;
  vtkNew<vtkPoints> points;
  points->InsertNextPoint(0.0, 0.0, 0.0);
  unstructured->SetPoints(points);
  ok &= ExpectError(camera, "The input is a vtkUnstructuredGrid", 256, nullptr, unstructured);
  {
    // As data, the way a script would pass them.
    vtkNew<vtkAdaptivePreintegratedVolumeMapper> mapper;
    vtkNew<vtkTest::ErrorObserver> errors;
    mapper->AddObserver(vtkCommand::ErrorEvent, errors);
    mapper->SetInputData(unstructured.GetPointer());
    if (mapper->GetInputDataObject(0, 0) != unstructured.GetPointer())
    {
      std::cerr << "SetInputData(vtkUnstructuredGrid) did not connect it\n";
      ok = false;
    }
    if (errors->GetError())
    {
      std::cerr << "SetInputData(vtkUnstructuredGrid) refused it: " << errors->GetErrorMessage()
                << "\n";
      ok = false;
    }
  }
  // A block of a composite input that is not an image.
  vtkNew<vtkMultiBlockDataSet> blocks;
  blocks->SetBlock(0, camera);
  blocks->SetBlock(1, rectilinear);
  ok &= ExpectError(camera, "may hold only vtkImageData blocks", 256, nullptr, blocks);
  return ok ? 0 : 1;
}
