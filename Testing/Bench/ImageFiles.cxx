#include "ImageFiles.h"

#include "AtomicFile.h"

#include "vtkDataArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPNGReader.h"
#include "vtkPointData.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfStdIO.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>

namespace apvReference
{

namespace
{

bool EndsWith(const std::string& s, const std::string& tail)
{
  if (s.size() < tail.size())
  {
    return false;
  }
  for (std::size_t k = 0; k < tail.size(); ++k)
  {
    if (std::tolower(static_cast<unsigned char>(s[s.size() - tail.size() + k])) != tail[k])
    {
      return false;
    }
  }
  return true;
}

} // namespace

//------------------------------------------------------------------------------
void WriteRGBAOpenEXR(const std::string& path, int width, int height, const double* rgba)
{
  if (width <= 0 || height <= 0 || !rgba)
  {
    throw std::runtime_error("cannot write '" + path + "': the image is empty");
  }
  // Float copies, top row first: OpenEXR's line 0 is the top of the picture.
  const std::size_t pixels = static_cast<std::size_t>(width) * height;
  std::vector<float> channels[4];
  for (std::vector<float>& c : channels)
  {
    c.resize(pixels);
  }
  for (int y = 0; y < height; ++y)
  {
    const std::size_t from = static_cast<std::size_t>(y) * width;
    const std::size_t to = static_cast<std::size_t>(height - 1 - y) * width;
    for (int x = 0; x < width; ++x)
    {
      for (int c = 0; c < 4; ++c)
      {
        channels[c][to + x] = static_cast<float>(rgba[4 * (from + x) + c]);
      }
    }
  }
  apv::WriteAtomically(path,
    [&](const std::string& file)
    {
      try
      {
        Imf::Header header(width, height);
        header.compression() = Imf::ZIP_COMPRESSION;
        const char* names[4] = { "R", "G", "B", "A" };
        Imf::FrameBuffer frame;
        for (int c = 0; c < 4; ++c)
        {
          header.channels().insert(names[c], Imf::Channel(Imf::FLOAT));
          frame.insert(names[c],
            Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(channels[c].data()), sizeof(float),
              sizeof(float) * static_cast<std::size_t>(width)));
        }
        // Through a stream of our own: OpenEXR writes the line offsets
        // when the OutputFile is destroyed, and a failed write there (a
        // full disk) is swallowed; the stream keeps its failbit.
        std::ofstream stream(file, std::ios::binary | std::ios::trunc);
        {
          Imf::StdOFStream out(stream, file.c_str());
          Imf::OutputFile exr(out, header);
          exr.setFrameBuffer(frame);
          exr.writePixels(height);
        }
        stream.close();
        if (!stream)
        {
          throw std::runtime_error("the file could not be written whole (is the disk full?)");
        }
      }
      catch (const std::exception& e)
      {
        throw std::runtime_error("cannot write OpenEXR file '" + path + "': " + e.what());
      }
    });
}

//------------------------------------------------------------------------------
void WriteTextFile(const std::string& path, const std::string& text)
{
  apv::WriteAtomically(path,
    [&](const std::string& file)
    {
      std::ofstream out(file, std::ios::binary | std::ios::trunc);
      out << text;
      out.close();
      if (!out)
      {
        throw std::runtime_error("cannot write '" + path + "'");
      }
    });
}

//------------------------------------------------------------------------------
ColorImage ReadOpenEXR(const std::string& path)
{
  try
  {
    Imf::InputFile file(path.c_str());
    const Imath::Box2i window = file.header().dataWindow();
    ColorImage image;
    image.Width = window.max.x - window.min.x + 1;
    image.Height = window.max.y - window.min.y + 1;
    const std::size_t pixels = static_cast<std::size_t>(image.Width) * image.Height;
    const Imf::ChannelList& list = file.header().channels();
    const bool alpha = list.findChannel("A") != nullptr;
    std::vector<float> channels[4];
    Imf::FrameBuffer frame;
    const char* names[4] = { "R", "G", "B", "A" };
    for (int c = 0; c < (alpha ? 4 : 3); ++c)
    {
      if (!list.findChannel(names[c]))
      {
        throw std::runtime_error(std::string("no channel ") + names[c]);
      }
      channels[c].assign(pixels, 0.0f);
      // Slices are addressed by absolute data-window coordinates.
      char* base = reinterpret_cast<char*>(channels[c].data()) -
        (static_cast<std::ptrdiff_t>(window.min.x) +
          static_cast<std::ptrdiff_t>(window.min.y) * image.Width) *
          static_cast<std::ptrdiff_t>(sizeof(float));
      frame.insert(names[c],
        Imf::Slice(
          Imf::FLOAT, base, sizeof(float), sizeof(float) * static_cast<std::size_t>(image.Width)));
    }
    file.setFrameBuffer(frame);
    file.readPixels(window.min.y, window.max.y);
    image.RGB.resize(3 * pixels);
    if (alpha)
    {
      image.Alpha.resize(pixels);
    }
    for (int y = 0; y < image.Height; ++y)
    {
      const std::size_t from = static_cast<std::size_t>(image.Height - 1 - y) * image.Width;
      const std::size_t to = static_cast<std::size_t>(y) * image.Width;
      for (int x = 0; x < image.Width; ++x)
      {
        for (int c = 0; c < 3; ++c)
        {
          image.RGB[3 * (to + x) + c] = channels[c][from + x];
        }
        if (alpha)
        {
          image.Alpha[to + x] = channels[3][from + x];
        }
      }
    }
    return image;
  }
  catch (const std::exception& e)
  {
    throw std::runtime_error("cannot read OpenEXR file '" + path + "': " + e.what());
  }
}

//------------------------------------------------------------------------------
ColorImage ReadPNG(const std::string& path)
{
  vtkNew<vtkPNGReader> reader;
  if (!std::filesystem::exists(path) || !reader->CanReadFile(path.c_str()))
  {
    throw std::runtime_error("cannot read PNG file '" + path + "'");
  }
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkImageData* data = reader->GetOutput();
  vtkDataArray* values = data->GetPointData()->GetScalars();
  int dims[3];
  data->GetDimensions(dims);
  if (!values || dims[2] != 1)
  {
    throw std::runtime_error("cannot read PNG file '" + path + "': no 2D image");
  }
  const int components = values->GetNumberOfComponents();
  const double scale = values->GetDataTypeSize() == 1 ? 1.0 / 255.0 : 1.0 / 65535.0;
  ColorImage image;
  image.Width = dims[0];
  image.Height = dims[1];
  const std::size_t pixels = static_cast<std::size_t>(dims[0]) * dims[1];
  image.RGB.resize(3 * pixels);
  // vtkPNGReader's point 0 is the bottom-left pixel of the picture.
  for (std::size_t p = 0; p < pixels; ++p)
  {
    for (int c = 0; c < 3; ++c)
    {
      const int from = components >= 3 ? c : 0; // gray (+ alpha): R = G = B
      image.RGB[3 * p + c] = values->GetComponent(static_cast<vtkIdType>(p), from) * scale;
    }
  }
  return image;
}

//------------------------------------------------------------------------------
ColorImage ReadImage(const std::string& path)
{
  if (EndsWith(path, ".exr"))
  {
    return ReadOpenEXR(path);
  }
  if (EndsWith(path, ".png"))
  {
    return ReadPNG(path);
  }
  throw std::runtime_error("'" + path + "' is neither .exr nor .png");
}

//------------------------------------------------------------------------------
void CompositeOver(ColorImage& image, const double background[3])
{
  if (image.Alpha.empty())
  {
    return;
  }
  const std::size_t pixels = image.Alpha.size();
  for (std::size_t p = 0; p < pixels; ++p)
  {
    for (int c = 0; c < 3; ++c)
    {
      image.RGB[3 * p + c] += (1.0 - image.Alpha[p]) * background[c];
    }
  }
}

} // namespace apvReference
