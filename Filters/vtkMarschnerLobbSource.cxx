#include "vtkMarschnerLobbSource.h"

#include "vtkDataArray.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkStreamingDemandDrivenPipeline.h"

#include <cmath>

vtkStandardNewMacro(vtkMarschnerLobbSource);

namespace
{
constexpr double Pi = 3.14159265358979323846;
}

//------------------------------------------------------------------------------
vtkMarschnerLobbSource::vtkMarschnerLobbSource()
  : Dimensions{ 41, 41, 41 }
  , Frequency(6.0)
  , Alpha(0.25)
  , OutputScalarType(VTK_FLOAT)
{
  this->SetNumberOfInputPorts(0);
}

//------------------------------------------------------------------------------
double vtkMarschnerLobbSource::Evaluate(
  double x, double y, double z, double frequency, double alpha)
{
  const double r = std::sqrt(x * x + y * y);
  const double rhoR = std::cos(2.0 * Pi * frequency * std::cos(Pi * r / 2.0));
  return (1.0 - std::sin(Pi * z / 2.0) + alpha * (1.0 + rhoR)) / (2.0 * (1.0 + alpha));
}

//------------------------------------------------------------------------------
int vtkMarschnerLobbSource::RequestInformation(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  for (int a = 0; a < 3; ++a)
  {
    if (this->Dimensions[a] < 2)
    {
      vtkErrorMacro("Dimensions must be at least 2 along every axis, got "
        << this->Dimensions[0] << " x " << this->Dimensions[1] << " x " << this->Dimensions[2]);
      return 0;
    }
  }
  if (this->OutputScalarType != VTK_FLOAT && this->OutputScalarType != VTK_DOUBLE)
  {
    vtkErrorMacro("OutputScalarType must be VTK_FLOAT or VTK_DOUBLE");
    return 0;
  }
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  const int extent[6] = { 0, this->Dimensions[0] - 1, 0, this->Dimensions[1] - 1, 0,
    this->Dimensions[2] - 1 };
  const double spacing[3] = { 2.0 / (this->Dimensions[0] - 1), 2.0 / (this->Dimensions[1] - 1),
    2.0 / (this->Dimensions[2] - 1) };
  const double origin[3] = { -1.0, -1.0, -1.0 };
  outInfo->Set(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), extent, 6);
  outInfo->Set(vtkDataObject::SPACING(), spacing, 3);
  outInfo->Set(vtkDataObject::ORIGIN(), origin, 3);
  vtkDataObject::SetPointDataActiveScalarInfo(outInfo, this->OutputScalarType, 1);
  // Pieces of any extent can be produced independently.
  outInfo->Set(CAN_PRODUCE_SUB_EXTENT(), 1);
  return 1;
}

//------------------------------------------------------------------------------
void vtkMarschnerLobbSource::ExecuteDataWithInformation(
  vtkDataObject* output, vtkInformation* outInfo)
{
  vtkImageData* image = this->AllocateOutputData(output, outInfo);
  if (!image)
  {
    return;
  }
  vtkDataArray* scalars = image->GetPointData()->GetScalars();
  scalars->SetName("MarschnerLobb");
  int extent[6];
  image->GetExtent(extent);
  const double* spacing = image->GetSpacing();
  const double* origin = image->GetOrigin();
  vtkIdType id = 0;
  for (int k = extent[4]; k <= extent[5]; ++k)
  {
    const double z = origin[2] + k * spacing[2];
    for (int j = extent[2]; j <= extent[3]; ++j)
    {
      const double y = origin[1] + j * spacing[1];
      for (int i = extent[0]; i <= extent[1]; ++i, ++id)
      {
        const double x = origin[0] + i * spacing[0];
        scalars->SetTuple1(id, Evaluate(x, y, z, this->Frequency, this->Alpha));
      }
    }
  }
}

//------------------------------------------------------------------------------
void vtkMarschnerLobbSource::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Dimensions: " << this->Dimensions[0] << " " << this->Dimensions[1] << " "
     << this->Dimensions[2] << "\n";
  os << indent << "Frequency: " << this->Frequency << "\n";
  os << indent << "Alpha: " << this->Alpha << "\n";
  os << indent << "OutputScalarType: " << this->OutputScalarType << "\n";
}
