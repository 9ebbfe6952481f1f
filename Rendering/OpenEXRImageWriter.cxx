#include "OpenEXRImageWriter.h"

#include "AtomicFile.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>
#include <ImfStdIO.h>

#include <cstddef>
#include <exception>
#include <fstream>
#include <stdexcept>

namespace apv
{

void WriteOpenEXR(const std::string& path, const RenderedImageView& image)
{
  if (image.Width <= 0 || image.Height <= 0 || !image.RGBA || !image.Depth || !image.SampleCount)
  {
    throw std::runtime_error("cannot write OpenEXR file '" + path + "': the image is empty");
  }
  try
  {
    Imf::Header header(image.Width, image.Height);
    header.compression() = Imf::ZIP_COMPRESSION;
    const char* rgba[4] = { "R", "G", "B", "A" };
    for (const char* name : rgba)
    {
      header.channels().insert(name, Imf::Channel(Imf::FLOAT));
    }
    header.channels().insert("Z", Imf::Channel(Imf::FLOAT));
    header.channels().insert(SampleCountChannel, Imf::Channel(Imf::UINT));

    // The buffers are bottom row first; OpenEXR's line 0 is the top. Point
    // each slice at the top row and walk rows with a negative stride.
    const std::ptrdiff_t w = image.Width;
    const std::ptrdiff_t top = (image.Height - 1) * w;
    Imf::FrameBuffer frame;
    for (int c = 0; c < 4; ++c)
    {
      frame.insert(rgba[c],
        Imf::Slice(Imf::FLOAT, (char*)(image.RGBA + 4 * top + c), 4 * sizeof(float),
          -4 * w * static_cast<std::ptrdiff_t>(sizeof(float))));
    }
    frame.insert("Z",
      Imf::Slice(Imf::FLOAT, (char*)(image.Depth + top), sizeof(float),
        -w * static_cast<std::ptrdiff_t>(sizeof(float))));
    frame.insert(SampleCountChannel,
      Imf::Slice(Imf::UINT, (char*)(image.SampleCount + top), sizeof(std::uint32_t),
        -w * static_cast<std::ptrdiff_t>(sizeof(std::uint32_t))));

    // Into a temporary file renamed over `path` when complete: a failed
    // write leaves what was there.
    WriteAtomically(path,
      [&](const std::string& temporary)
      {
        // Through a stream of our own: OpenEXR writes the line offsets
        // when the OutputFile is destroyed, and a failed write there (a
        // full disk) is swallowed; the stream keeps its failbit.
        std::ofstream stream(temporary, std::ios::binary | std::ios::trunc);
        {
          Imf::StdOFStream out(stream, temporary.c_str());
          Imf::OutputFile file(out, header);
          file.setFrameBuffer(frame);
          file.writePixels(image.Height);
        }
        stream.close();
        if (!stream)
        {
          throw std::runtime_error("the file could not be written whole (is the disk full?)");
        }
      });
  }
  catch (const std::exception& e)
  {
    throw std::runtime_error("cannot write OpenEXR file '" + path + "': " + e.what());
  }
}

} // namespace apv
