#include "vtkVolumeSceneReader.h"

#include "SceneFile.h"

#include "vtkDataArray.h"
#include "vtkExtractVOI.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkStreamingDemandDrivenPipeline.h"

#include <algorithm>
#include <array>
#include <string>

vtkStandardNewMacro(vtkVolumeSceneReader);

struct vtkVolumeSceneReader::Internals
{
  // The scene as last parsed, and when: RequestInformation parses again
  // only when the file name changed (the reader was modified).
  std::string ParsedFile;
  vtkMTimeType ParsedTime = 0;
  apvScenes::VolumeDescription Volume;
  // Formats whose geometry only the file knows are read whole here, once.
  vtkSmartPointer<vtkImageData> Whole;
  int WholeExtent[6] = { 0, -1, 0, -1, 0, -1 };
  double Origin[3] = { 0.0, 0.0, 0.0 };
  double Spacing[3] = { 1.0, 1.0, 1.0 };
  int ScalarType = VTK_FLOAT;
};

//------------------------------------------------------------------------------
vtkVolumeSceneReader::vtkVolumeSceneReader()
  : Impl(new Internals)
{
  this->SetNumberOfInputPorts(0);
}

//------------------------------------------------------------------------------
vtkVolumeSceneReader::~vtkVolumeSceneReader()
{
  this->SetFileName(nullptr);
}

//------------------------------------------------------------------------------
int vtkVolumeSceneReader::CanReadFile(const char* fileName)
{
  if (!fileName || !*fileName)
  {
    return 0;
  }
  try
  {
    apvScenes::ReadSceneFile(fileName);
    return 1;
  }
  catch (const std::exception&)
  {
    return 0;
  }
}

//------------------------------------------------------------------------------
int vtkVolumeSceneReader::RequestInformation(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  Internals& impl = *this->Impl;
  if (!this->FileName || !*this->FileName)
  {
    vtkErrorMacro("No FileName: set the scene file (JSON) whose volume to read");
    return 0;
  }
  try
  {
    if (impl.ParsedFile != this->FileName || impl.ParsedTime < this->GetMTime())
    {
      impl.Whole = nullptr;
      impl.ParsedFile.clear();
      const apvScenes::SceneDescription scene = apvScenes::ReadSceneFile(this->FileName);
      impl.Volume = scene.Volume;
      const apvScenes::VolumeDescription& v = impl.Volume;
      if ((v.Format == "raw" || v.Format == "zfp") && v.Dims)
      {
        // Headerless: the scene file is the whole geometry.
        const std::array<int, 3>& d = *v.Dims;
        const int extent[6] = { 0, d[0] - 1, 0, d[1] - 1, 0, d[2] - 1 };
        std::copy(extent, extent + 6, impl.WholeExtent);
        for (int a = 0; a < 3; ++a)
        {
          impl.Origin[a] = v.Origin ? (*v.Origin)[a] : 0.0;
          impl.Spacing[a] = v.Spacing ? (*v.Spacing)[a] : 1.0;
        }
        impl.ScalarType = apvScenes::VTKTypeOf(v.Type);
      }
      else
      {
        // The file's header (or the signal) decides: read it whole, kept
        // until RequestData cuts the piece from it.
        impl.Whole = apvScenes::ReadVolume(v);
        impl.Whole->GetExtent(impl.WholeExtent);
        impl.Whole->GetOrigin(impl.Origin);
        impl.Whole->GetSpacing(impl.Spacing);
        impl.ScalarType = impl.Whole->GetPointData()->GetScalars()->GetDataType();
      }
      impl.ParsedFile = this->FileName;
      impl.ParsedTime = this->GetMTime();
    }
  }
  catch (const std::exception& e)
  {
    vtkErrorMacro(<< e.what());
    return 0;
  }
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  outInfo->Set(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), impl.WholeExtent, 6);
  outInfo->Set(vtkDataObject::ORIGIN(), impl.Origin, 3);
  outInfo->Set(vtkDataObject::SPACING(), impl.Spacing, 3);
  // Pieces, not arbitrary sub-extents: the reader answers a piece request
  // with the piece's z slab (ZSlabPiece), the split of the command line,
  // so that raw files are read for the slab's slices alone and every path
  // cuts the volume the same way.
  outInfo->Set(CAN_HANDLE_PIECE_REQUEST(), 1);
  vtkDataObject::SetPointDataActiveScalarInfo(outInfo, impl.ScalarType, 1);
  return 1;
}

//------------------------------------------------------------------------------
int vtkVolumeSceneReader::RequestData(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  Internals& impl = *this->Impl;
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  vtkImageData* output = vtkImageData::GetData(outInfo);
  if (!output || impl.ParsedFile.empty())
  {
    vtkErrorMacro("No scene read: RequestInformation failed or was not run");
    return 0;
  }
  const int pieces =
    std::max(1, outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_PIECES()));
  const int pieceNumber = outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_PIECE_NUMBER());
  int piece[6];
  std::copy(impl.WholeExtent, impl.WholeExtent + 6, piece);
  output->Initialize();
  if (pieces > 1 && !apvScenes::ZSlabPiece(impl.WholeExtent, pieceNumber, pieces, piece))
  {
    // More pieces than slabs of cells: this one holds none.
    impl.Whole = nullptr;
    return 1;
  }
  try
  {
    vtkSmartPointer<vtkImageData> image;
    const bool whole = piece[0] == impl.WholeExtent[0] && piece[1] == impl.WholeExtent[1] &&
      piece[2] == impl.WholeExtent[2] && piece[3] == impl.WholeExtent[3] &&
      piece[4] == impl.WholeExtent[4] && piece[5] == impl.WholeExtent[5];
    if (impl.Whole && whole)
    {
      image = impl.Whole;
    }
    else if (impl.Whole)
    {
      vtkNew<vtkExtractVOI> cut;
      cut->SetInputData(impl.Whole);
      cut->SetVOI(piece);
      cut->Update();
      image = cut->GetOutput();
    }
    else
    {
      image = apvScenes::ReadVolume(impl.Volume, whole ? nullptr : piece);
    }
    output->ShallowCopy(image);
  }
  catch (const std::exception& e)
  {
    vtkErrorMacro(<< e.what());
    output->Initialize();
    return 0;
  }
  // A volume read whole for its header is not kept beside the piece (each
  // process would hold the whole volume); a later request reads again.
  impl.Whole = nullptr;
  return 1;
}

//------------------------------------------------------------------------------
void vtkVolumeSceneReader::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "FileName: " << (this->FileName ? this->FileName : "(none)") << "\n";
}
