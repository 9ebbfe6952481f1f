// SPDX-License-Identifier: BSD-3-Clause
// Simulates the assignment of measured patches to many processes: reads a
// patch report of apvRenderVolume (--patch-report: each patch's entropy, its
// calibrated estimate and its measured sampling CPU seconds), assigns the
// patches to k processes with each method and estimate (the core's own
// apv::AssignPatches), and prints, per k and configuration, the makespan
// that the measured costs give (the largest per-process sum), its ratio to
// the mean, and the speed-up over the contiguous baseline.
//
//   apvSimulateAssignment REPORT.csv K [K ...]
// Output: CSV on stdout,
//   processes,method,estimate,makespan_seconds,imbalance,speedup_over_contiguous
#include "PatchAssignment.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace
{
std::vector<std::string> Split(const std::string& line)
{
  std::vector<std::string> fields;
  std::stringstream in(line);
  std::string f;
  while (std::getline(in, f, ','))
    fields.push_back(f);
  return fields;
}
} // namespace

int main(int argc, char* argv[])
{
  if (argc < 3)
  {
    std::cerr << "usage: apvSimulateAssignment REPORT.csv K [K ...]\n";
    return 2;
  }
  std::ifstream in(argv[1]);
  if (!in)
  {
    std::cerr << "apvSimulateAssignment: cannot open '" << argv[1] << "'\n";
    return 1;
  }
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = Split(line);
  auto column = [&](const std::string& name) -> std::size_t
  {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end())
    {
      std::cerr << "apvSimulateAssignment: '" << argv[1] << "' has no column '" << name << "'\n";
      std::exit(1);
    }
    return std::size_t(it - header.begin());
  };
  const std::size_t entropyColumn = column("entropy"), estimateColumn = column("samples_estimate"),
                    measuredColumn = column("sampling_cpu_seconds");
  std::vector<double> entropy, estimate, measured;
  while (std::getline(in, line))
  {
    const std::vector<std::string> f = Split(line);
    if (f.size() != header.size())
    {
      std::cerr << "apvSimulateAssignment: a short row in '" << argv[1] << "'\n";
      return 1;
    }
    entropy.push_back(std::stod(f[entropyColumn]));
    estimate.push_back(std::stod(f[estimateColumn]));
    measured.push_back(std::stod(f[measuredColumn]));
  }
  struct Configuration
  {
    apv::AssignmentMethod Method;
    const char* Estimate;
    const std::vector<double>* Costs;
  };
  const std::vector<Configuration> configurations = {
    { apv::AssignmentMethod::Contiguous, "none", &entropy },
    { apv::AssignmentMethod::RoundRobin, "none", &entropy },
    { apv::AssignmentMethod::Paper, "entropy", &entropy },
    { apv::AssignmentMethod::LongestProcessingTime, "entropy", &entropy },
    { apv::AssignmentMethod::Paper, "samples", &estimate },
    { apv::AssignmentMethod::LongestProcessingTime, "samples", &estimate },
    // The bound no estimate can beat: LPT on the measured costs themselves.
    { apv::AssignmentMethod::LongestProcessingTime, "measured", &measured },
  };
  std::printf("processes,method,estimate,makespan_seconds,imbalance,speedup_over_contiguous\n");
  for (int a = 2; a < argc; ++a)
  {
    const int k = std::stoi(argv[a]);
    double contiguous = 0.0;
    for (const Configuration& c : configurations)
    {
      const std::vector<double> loads =
        apv::ProcessLoads(measured, apv::AssignPatches(*c.Costs, k, c.Method), k);
      const double makespan = *std::max_element(loads.begin(), loads.end());
      if (c.Method == apv::AssignmentMethod::Contiguous)
        contiguous = makespan;
      std::printf("%d,%s,%s,%.9g,%.6g,%.6g\n", k, apv::AssignmentMethodName(c.Method), c.Estimate,
        makespan, apv::LoadImbalance(loads), makespan > 0.0 ? contiguous / makespan : 1.0);
    }
  }
  return 0;
}
