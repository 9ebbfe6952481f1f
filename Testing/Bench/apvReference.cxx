// apvReference: the converged reference image of a scene file, against
// which the accuracy-time study scores every renderer (ReferenceRenderer.h
// says what is computed and how; it shares no code with the project's
// numerical core).
//
//   apvReference --scene-file Testing/Scenes/engine.json --output ref/engine
//                [--size WxH] [--step-voxels F] [--threads N]
//                [--check-convergence] [--target-rms R [--max-levels N]]
//
// Writes PREFIX.exr (float R, G, B, A premultiplied, top row first) and
// PREFIX.json (what was computed), both atomically, and prints `key: value`
// lines. --check-convergence renders at h and at h/2, reports the RMS and
// largest change of RGB between them and writes the h/2 image; it says
// whether the RMS change is below the target (--target-rms, 1e-5 unless
// given). --target-rms R halves h until the RMS change is below R, rendering
// at most --max-levels images (4 unless given), and reports every level.
#include "ImageFiles.h"
#include "ReferenceRenderer.h"
#include "SceneFile.h"

#include "vtkCamera.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkSmartPointer.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <exception>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace
{

struct Options
{
  std::string SceneFile;
  std::string Output;
  int Width = 0; // 0: the scene's image size
  int Height = 0;
  double StepVoxels = 1.0 / 16.0;
  int Threads = 0;
  bool CheckConvergence = false;
  bool Iterate = false; // --target-rms given
  double TargetRMS = 1e-5;
  int MaxLevels = 4;
};

[[noreturn]] void Usage(const std::string& problem)
{
  std::cerr << "apvReference: " << problem << "\n"
            << "usage: apvReference --scene-file JSON --output PREFIX [--size WxH]\n"
               "         [--step-voxels F (1/16)] [--threads N (all cores)]\n"
               "         [--check-convergence] [--target-rms R [--max-levels N (4)]]\n";
  std::exit(2);
}

Options Parse(int argc, char* argv[])
{
  Options o;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    auto value = [&]() -> std::string
    {
      if (i + 1 >= argc)
      {
        Usage("missing value after " + a);
      }
      return argv[++i];
    };
    try
    {
      if (a == "--scene-file")
        o.SceneFile = value();
      else if (a == "--output")
        o.Output = value();
      else if (a == "--size")
      {
        const std::string s = value();
        if (std::sscanf(s.c_str(), "%dx%d", &o.Width, &o.Height) != 2 || o.Width <= 0 ||
          o.Height <= 0)
          Usage("--size takes WIDTHxHEIGHT, got '" + s + "'");
      }
      else if (a == "--step-voxels")
        o.StepVoxels = std::stod(value());
      else if (a == "--threads")
        o.Threads = std::stoi(value());
      else if (a == "--check-convergence")
        o.CheckConvergence = true;
      else if (a == "--target-rms")
      {
        o.TargetRMS = std::stod(value());
        o.Iterate = true;
        o.CheckConvergence = true;
      }
      else if (a == "--max-levels")
        o.MaxLevels = std::stoi(value());
      else
        Usage("unknown option " + a);
    }
    catch (const std::logic_error&)
    {
      Usage("bad number after " + a);
    }
  }
  if (o.SceneFile.empty() || o.Output.empty())
    Usage("--scene-file and --output are required");
  if (!(o.StepVoxels > 0.0))
    Usage("--step-voxels must be positive");
  if (!(o.TargetRMS > 0.0))
    Usage("--target-rms must be positive");
  if (o.MaxLevels < 2)
    Usage("--max-levels must be at least 2");
  return o;
}

std::string Now()
{
  const std::time_t t = std::time(nullptr);
  char text[64];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%S%z", std::localtime(&t));
  return text;
}

} // namespace

int main(int argc, char* argv[])
{
  const Options options = Parse(argc, argv);
  const auto start = std::chrono::steady_clock::now();
  try
  {
    const apvScenes::SceneDescription scene = apvScenes::ReadSceneFile(options.SceneFile);
    vtkSmartPointer<vtkImageData> volume = apvScenes::ReadVolume(scene.Volume);
    const apvReference::TransferFunction tf =
      apvReference::TransferFunction::FromScene(scene.TransferFunction);
    vtkNew<vtkCamera> camera;
    apvScenes::ApplyCamera(scene.Camera, camera);
    // Lit by the scenes' white headlight (apvScenes::PlaceCamera).
    const apvReference::Lighting lighting =
      apvReference::Lighting::FromScene(scene.TransferFunction, camera);

    double spacing[3];
    volume->GetSpacing(spacing);
    const double minSpacing = std::min(spacing[0], std::min(spacing[1], spacing[2]));
    apvReference::RenderSettings settings;
    settings.Width = options.Width > 0 ? options.Width : scene.ImageSize[0];
    settings.Height = options.Height > 0 ? options.Height : scene.ImageSize[1];
    settings.Threads = options.Threads > 0
      ? options.Threads
      : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
    int dims[3];
    volume->GetDimensions(dims);
    std::cout.precision(10);
    std::cout << "scene-file: " << options.SceneFile << "\n"
              << "image: " << settings.Width << "x" << settings.Height << "\n"
              << "threads: " << settings.Threads << "\n"
              << "volume-dims: " << dims[0] << " " << dims[1] << " " << dims[2] << "\n"
              << "min-spacing: " << minSpacing << "\n";

    // Level 1 at h, level 2 at h/2, ...: each compared with the one before.
    const int levels = options.Iterate ? options.MaxLevels : (options.CheckConvergence ? 2 : 1);
    nlohmann::json levelList = nlohmann::json::array();
    apvReference::Image previous, current;
    double stepVoxels = options.StepVoxels;
    apvReference::Difference change;
    bool converged = false;
    int level = 1;
    for (;; ++level, stepVoxels *= 0.5)
    {
      settings.Step = stepVoxels * minSpacing;
      current = apvReference::Render(volume, tf, camera, settings, lighting);
      nlohmann::json entry = { { "step_voxels", stepVoxels }, { "step_world", settings.Step },
        { "seconds", current.Seconds }, { "samples", current.Samples } };
      std::cout << "level-" << level << "-step-voxels: " << stepVoxels << "\n"
                << "level-" << level << "-seconds: " << current.Seconds << "\n"
                << "level-" << level << "-samples: " << current.Samples << "\n";
      if (level > 1)
      {
        change = apvReference::CompareRGB(previous, current);
        converged = change.RMS < options.TargetRMS;
        entry["rms_change"] = change.RMS;
        entry["max_change"] = change.Max;
        std::cout << "level-" << level << "-rms-change: " << change.RMS << "\n"
                  << "level-" << level << "-max-change: " << change.Max << "\n"
                  << std::flush;
      }
      levelList.push_back(entry);
      if (level >= levels || (level > 1 && converged))
      {
        break;
      }
      previous = std::move(current);
    }

    const std::string exr = options.Output + ".exr";
    const std::string sidecar = options.Output + ".json";
    const std::filesystem::path folder = std::filesystem::path(exr).parent_path();
    if (!folder.empty())
    {
      std::filesystem::create_directories(folder);
    }
    apvReference::WriteRGBAOpenEXR(exr, current.Width, current.Height, current.RGBA.data());
    const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    nlohmann::json info = { { "scene_file", std::filesystem::absolute(options.SceneFile).string() },
      { "description", scene.Description }, { "image_size", { settings.Width, settings.Height } },
      { "threads", settings.Threads }, { "min_spacing", minSpacing }, { "step_voxels", stepVoxels },
      { "step_world", stepVoxels * minSpacing }, { "levels", levelList },
      { "samples", current.Samples }, { "seconds", seconds }, { "written", Now() },
      { "exr", std::filesystem::absolute(exr).string() },
      { "model",
        "emission-absorption, trilinear field, exact piecewise-linear transfer functions "
        "(opacity clamped to 1 - 2^-20), midpoint rule at step_voxels x min_spacing" } };
    if (options.CheckConvergence)
    {
      info["convergence_rms"] = change.RMS;
      info["convergence_max"] = change.Max;
      info["target_rms"] = options.TargetRMS;
      info["converged"] = converged;
    }
    apvReference::WriteTextFile(sidecar, info.dump(2) + "\n");

    std::cout << "reference-step-voxels: " << stepVoxels << "\n"
              << "reference-step-world: " << stepVoxels * minSpacing << "\n";
    if (options.CheckConvergence)
    {
      std::cout << "convergence-rms: " << change.RMS << "\n"
                << "convergence-max: " << change.Max << "\n"
                << "convergence-target: " << options.TargetRMS << "\n"
                << "converged: " << (converged ? "yes" : "no") << "\n";
      if (!converged)
      {
        std::cout << "convergence-warning: the RMS change " << change.RMS << " from step "
                  << 2.0 * stepVoxels << " to " << stepVoxels << " voxel is not below "
                  << options.TargetRMS
                  << (options.Iterate ? " after --max-levels levels: raise --max-levels"
                                      : ": halve --step-voxels (or use --target-rms)")
                  << "\n";
      }
    }
    else
    {
      std::cout << "converged: unchecked\n";
    }
    std::cout << "samples: " << current.Samples << "\n"
              << "seconds: " << seconds << "\n"
              << "exr: " << exr << "\n"
              << "json: " << sidecar << "\n";
  }
  catch (const std::exception& e)
  {
    std::cerr << "apvReference: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
