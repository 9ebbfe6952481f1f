// Progress events, which ParaView's progress bar follows: a frame goes from
// 0 to 1 without going back, names its stage in the progress text, reports
// a table build in the table's share of the frame (with values in between
// when the build is long) and reports between batches of tiles of an image
// of over two million pixels. A frame without a table build reports no
// table stage. Progress comes from the rendering thread only.
#include "TestUtilities.h"
#include "vtkAdaptivePreintegratedVolumeMapper.h"
#include "vtkCallbackCommand.h"
#include "vtkCamera.h"
#include "vtkCommand.h"

#include <algorithm>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

namespace
{
struct Report
{
  double Progress;
  std::string Text;
};

struct Recorder
{
  std::vector<Report> Reports;
  std::thread::id Renderer = std::this_thread::get_id();
  bool OtherThread = false;

  static void Hear(vtkObject* caller, unsigned long, void* clientData, void*)
  {
    auto* self = static_cast<Recorder*>(clientData);
    auto* mapper = static_cast<vtkAdaptivePreintegratedVolumeMapper*>(caller);
    const char* text = mapper->GetProgressText();
    self->Reports.push_back({ mapper->GetProgress(), text ? text : "" });
    self->OtherThread = self->OtherThread || std::this_thread::get_id() != self->Renderer;
  }
};

const char* const TableText = "building the preintegration table";
const char* const RaysText = "casting rays";

// The checks every frame passes; returns the number of failures.
int CheckFrame(const Recorder& recorder, const char* what)
{
  int failures = 0;
  auto fail = [&](const std::string& why)
  {
    std::cerr << what << ": " << why << "\n";
    ++failures;
  };
  // vtkVolume::Update runs the mapper's own pipeline pass when its input
  // changed, and VTK's executive reports 0 and 1 for it, with no text,
  // before the frame: the frame is what follows.
  std::vector<Report> r = recorder.Reports;
  const auto frameStart =
    std::find_if(r.begin(), r.end(), [](const Report& x) { return !x.Text.empty(); });
  if (std::any_of(r.begin(), frameStart,
        [](const Report& x) { return x.Progress != 0.0 && x.Progress != 1.0; }))
  {
    fail("reports between 0 and 1 before the frame");
  }
  r.erase(r.begin(), frameStart);
  if (r.size() < 2 || r.front().Progress != 0.0 || r.back().Progress != 1.0)
  {
    fail("does not go from 0 to 1");
    return failures;
  }
  for (std::size_t k = 1; k < r.size(); ++k)
  {
    if (r[k].Progress < r[k - 1].Progress)
    {
      fail("goes back from " + std::to_string(r[k - 1].Progress) + " to " +
        std::to_string(r[k].Progress));
    }
    if (r[k].Text != TableText && r[k].Text != RaysText)
    {
      fail("reports with the text '" + r[k].Text + "'");
    }
  }
  if (recorder.OtherThread)
  {
    fail("reported from a thread other than the renderer's");
  }
  return failures;
}
}

int TestAdaptiveVolumeMapperProgress(int, char*[])
{
  int failures = 0;
  const apvScenes::Scene scene = apvScenes::MakeMarschnerLobbScene(17);
  vtkNew<vtkAdaptivePreintegratedVolumeMapper> mapper;
  // A table of 1024^2 x 16 entries takes long enough for reports in between.
  mapper->SetTransferFunctionSize(1024);
  mapper->SetNumberOfThreads(2);
  apvTest::SceneWindow view(scene, mapper, 64, 64);
  Recorder recorder;
  vtkNew<vtkCallbackCommand> hear;
  hear->SetCallback(&Recorder::Hear);
  hear->SetClientData(&recorder);
  mapper->AddObserver(vtkCommand::ProgressEvent, hear);

  view.Window->Render();
  failures += CheckFrame(recorder, "first frame");
  const double tableSeconds = mapper->GetLastTableBuildSeconds();
  std::size_t tableReports = 0, inside = 0;
  for (const Report& r : recorder.Reports)
  {
    if (r.Text.empty())
    {
      continue; // the pipeline pass before the frame
    }
    if (r.Text == TableText)
    {
      ++tableReports;
      inside += r.Progress > 0.0 && r.Progress < 0.2;
      if (r.Progress > 0.2)
      {
        std::cerr << "first frame: the table reports " << r.Progress << ", past its share 0.2\n";
        ++failures;
      }
    }
    else if (tableReports > 0 && r.Progress < 0.2)
    {
      std::cerr << "first frame: the rays report " << r.Progress << " after the table's 0.2\n";
      ++failures;
    }
  }
  std::cout << "first frame: " << mapper->GetLastRenderSeconds() << " s, table " << tableSeconds
            << " s, " << recorder.Reports.size() << " reports, " << tableReports
            << " during the table (" << inside << " strictly inside its share)\n";
  if (tableReports == 0)
  {
    std::cerr << "first frame: the table build was not reported\n";
    ++failures;
  }
  if (tableSeconds > 4 * 0.05 && inside == 0)
  {
    std::cerr << "first frame: a build of " << tableSeconds << " s reported only its ends\n";
    ++failures;
  }
  if (mapper->GetProgressText() != nullptr)
  {
    std::cerr << "the progress text outlives the frame: " << mapper->GetProgressText() << "\n";
    ++failures;
  }

  // A camera move: no table, rays only.
  recorder.Reports.clear();
  view.Renderer->GetActiveCamera()->Azimuth(10.0);
  view.Window->Render();
  failures += CheckFrame(recorder, "camera move");
  for (const Report& r : recorder.Reports)
  {
    if (r.Text == TableText)
    {
      std::cerr << "camera move: reports a table build it did not do\n";
      ++failures;
      break;
    }
  }

  // An image of over 2^21 covered pixels is cast in batches, reported
  // between them. The default table size and uniform sampling keep that
  // frame short: the adaptive default places some 200 samples per ray in
  // this small, steep field (23 s at 1500^2 on this VM).
  mapper->SetTransferFunctionSize(256);
  mapper->SetSamplingMethodToUniform();
  recorder.Reports.clear();
  view.Window->SetOffScreenRendering(1);
  view.Window->SetSize(1500, 1500);
  view.Renderer->ResetCamera();
  view.Renderer->GetActiveCamera()->Zoom(1.6);
  view.Window->Render();
  failures += CheckFrame(recorder, "large image");
  std::size_t between = 0;
  for (const Report& r : recorder.Reports)
  {
    between += r.Progress > 0.0 && r.Progress < 1.0;
  }
  std::cout << "large image: " << mapper->GetLastRenderSeconds() << " s, "
            << mapper->GetLastNumberOfSamples() << " samples, "
            << mapper->GetLastNumberOfCellVisits() << " cells, " << recorder.Reports.size()
            << " reports, " << between << " between 0 and 1\n";
  if (between == 0)
  {
    std::cerr << "large image: no report between 0 and 1\n";
    ++failures;
  }
  return failures == 0 ? 0 : 1;
}
