// SPDX-License-Identifier: BSD-3-Clause
#include "PatchIndex.h"

#include "AtomicFile.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace apv
{

namespace
{
constexpr const char* IndexFormat = "apv-entropy-patches";
constexpr const char* SeriesFormat = "apv-entropy-patch-series";
constexpr int Version = 1;

nlohmann::json Load(const std::string& path)
{
  std::ifstream in(path, std::ios::binary);
  if (!in)
  {
    throw std::runtime_error("cannot open the patch metadata '" + path + "'");
  }
  std::stringstream text;
  text << in.rdbuf();
  try
  {
    return nlohmann::json::parse(text.str());
  }
  catch (const nlohmann::json::exception& e)
  {
    throw std::runtime_error(
      "the patch metadata '" + path + "' is not valid JSON (truncated or corrupt?): " + e.what());
  }
}

/// The field `key` of `object`, of the JSON type `check` accepts.
const nlohmann::json& Field(const nlohmann::json& object, const char* key, const std::string& where,
  bool (nlohmann::json::*check)() const noexcept, const char* type)
{
  if (!object.is_object() || !object.contains(key))
  {
    throw std::runtime_error(where + ": missing '" + key + "'");
  }
  const nlohmann::json& value = object.at(key);
  if (!(value.*check)())
  {
    throw std::runtime_error(where + ": '" + key + "' is not " + type);
  }
  return value;
}

double Number(const nlohmann::json& object, const char* key, const std::string& where)
{
  const double v = Field(object, key, where, &nlohmann::json::is_number, "a number").get<double>();
  if (!std::isfinite(v))
  {
    throw std::runtime_error(where + ": '" + key + "' is not finite");
  }
  return v;
}

std::string Text(const nlohmann::json& object, const char* key, const std::string& where)
{
  return Field(object, key, where, &nlohmann::json::is_string, "a string").get<std::string>();
}

void CheckFormat(const nlohmann::json& root, const char* format, const std::string& path)
{
  const std::string where = "patch metadata '" + path + "'";
  if (Text(root, "format", where) != format)
  {
    throw std::runtime_error(where + ": the format is '" + root.at("format").get<std::string>() +
      "', expected '" + format + "'");
  }
  if (Number(root, "version", where) != Version)
  {
    throw std::runtime_error(where + ": version " + root.at("version").dump() +
      " is not supported (this build reads version 1)");
  }
}

void Write(const std::string& path, const nlohmann::json& root)
{
  WriteAtomically(path,
    [&](const std::string& temporary)
    {
      std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
      out << root.dump(1) << "\n";
      out.close();
      if (!out)
      {
        throw std::runtime_error("cannot write the patch metadata '" + path + "'");
      }
    });
}
} // namespace

bool IsPatchSeries(const std::string& path)
{
  const nlohmann::json root = Load(path);
  const std::string where = "patch metadata '" + path + "'";
  const std::string format = Text(root, "format", where);
  if (format != IndexFormat && format != SeriesFormat)
  {
    throw std::runtime_error(where + ": the format is '" + format + "', expected '" + IndexFormat +
      "' or '" + SeriesFormat + "'");
  }
  return format == SeriesFormat;
}

PatchIndex ReadPatchIndex(const std::string& path)
{
  const nlohmann::json root = Load(path);
  CheckFormat(root, IndexFormat, path);
  const std::string where = "patch metadata '" + path + "'";
  PatchIndex index;
  index.Array = Text(root, "array", where);
  const nlohmann::json& histogram =
    Field(root, "histogram", where, &nlohmann::json::is_object, "an object");
  index.Bins.Count = int(Number(histogram, "bins", where + ", histogram"));
  index.Bins.Minimum = Number(histogram, "minimum", where + ", histogram");
  index.Bins.Maximum = Number(histogram, "maximum", where + ", histogram");
  if (index.Bins.Count < 1 || index.Bins.Maximum < index.Bins.Minimum)
  {
    throw std::runtime_error(where + ": the histogram has fewer than one bin or a reversed range");
  }
  index.Generation = Text(root, "generation", where);
  if (root.contains("time"))
  {
    index.HasTime = true;
    index.Time = Number(root, "time", where);
  }
  const nlohmann::json& patches =
    Field(root, "patches", where, &nlohmann::json::is_array, "an array");
  index.HasSamples = !patches.empty();
  for (std::size_t i = 0; i < patches.size(); ++i)
  {
    const nlohmann::json& p = patches[i];
    const std::string at = where + ", patch " + std::to_string(i);
    if (Number(p, "id", at) != double(i))
    {
      throw std::runtime_error(at + ": its id is " + p.at("id").dump() + "; ids must be 0, 1, ...");
    }
    PatchRecord r;
    r.File = Text(p, "file", at);
    const nlohmann::json& extent = Field(p, "extent", at, &nlohmann::json::is_array, "an array");
    if (extent.size() != 6)
    {
      throw std::runtime_error(at + ": 'extent' needs 6 integers");
    }
    for (std::size_t c = 0; c < 6; ++c)
    {
      if (!extent[c].is_number_integer())
      {
        throw std::runtime_error(at + ": 'extent' needs 6 integers");
      }
      r.Extent[c] = extent[c].get<int>();
    }
    for (int a = 0; a < 3; ++a)
    {
      if (r.Extent[std::size_t(2 * a)] > r.Extent[std::size_t(2 * a + 1)])
      {
        throw std::runtime_error(at + ": the extent is empty");
      }
    }
    r.Entropy = Number(p, "entropy", at);
    if (r.Entropy < 0.0)
    {
      throw std::runtime_error(at + ": a negative entropy");
    }
    if (p.contains("samples"))
    {
      r.Samples = Number(p, "samples", at);
    }
    else
    {
      index.HasSamples = false;
    }
    // A patch without a finite value has a null range.
    r.Minimum = p.contains("minimum") && p.at("minimum").is_number() ? p.at("minimum").get<double>()
                                                                     : std::nan("");
    r.Maximum = p.contains("maximum") && p.at("maximum").is_number() ? p.at("maximum").get<double>()
                                                                     : std::nan("");
    r.FiniteValues = Number(p, "finite_values", at);
    r.NonFiniteValues = Number(p, "non_finite_values", at);
    r.FileBytes = Number(p, "bytes", at);
    r.Holder = -1;
    r.LocalIndex = int(i);
    index.Patches.push_back(r);
  }
  return index;
}

std::vector<PatchSeriesStep> ReadPatchSeries(const std::string& path)
{
  const nlohmann::json root = Load(path);
  CheckFormat(root, SeriesFormat, path);
  const std::string where = "patch series '" + path + "'";
  std::vector<PatchSeriesStep> steps;
  const nlohmann::json& list = Field(root, "steps", where, &nlohmann::json::is_array, "an array");
  for (std::size_t i = 0; i < list.size(); ++i)
  {
    const std::string at = where + ", step " + std::to_string(i);
    PatchSeriesStep step;
    step.Time = Number(list[i], "time", at);
    step.Index = Text(list[i], "index", at);
    if (!steps.empty() && !(step.Time > steps.back().Time))
    {
      throw std::runtime_error(at + ": the times must increase");
    }
    steps.push_back(step);
  }
  return steps;
}

void WritePatchIndex(const std::string& path, const PatchIndex& index)
{
  nlohmann::json root;
  root["format"] = IndexFormat;
  root["version"] = Version;
  root["array"] = index.Array;
  root["histogram"] = { { "bins", index.Bins.Count }, { "minimum", index.Bins.Minimum },
    { "maximum", index.Bins.Maximum }, { "entropy_unit", "bit" } };
  root["generation"] = index.Generation;
  if (index.HasTime)
  {
    root["time"] = index.Time;
  }
  nlohmann::json patches = nlohmann::json::array();
  for (std::size_t i = 0; i < index.Patches.size(); ++i)
  {
    const PatchRecord& r = index.Patches[i];
    nlohmann::json p;
    p["id"] = i;
    p["file"] = r.File;
    p["extent"] = r.Extent;
    p["entropy"] = r.Entropy;
    if (index.HasSamples)
    {
      p["samples"] = r.Samples;
    }
    // JSON has no NaN: a patch without a finite value has null bounds.
    p["minimum"] = std::isfinite(r.Minimum) ? nlohmann::json(r.Minimum) : nlohmann::json();
    p["maximum"] = std::isfinite(r.Maximum) ? nlohmann::json(r.Maximum) : nlohmann::json();
    p["finite_values"] = r.FiniteValues;
    p["non_finite_values"] = r.NonFiniteValues;
    p["bytes"] = r.FileBytes;
    patches.push_back(p);
  }
  root["patches"] = patches;
  Write(path, root);
}

void WritePatchSeries(const std::string& path, const std::vector<PatchSeriesStep>& steps)
{
  nlohmann::json root;
  root["format"] = SeriesFormat;
  root["version"] = Version;
  nlohmann::json list = nlohmann::json::array();
  for (const PatchSeriesStep& s : steps)
  {
    list.push_back({ { "time", s.Time }, { "index", s.Index } });
  }
  root["steps"] = list;
  Write(path, root);
}

void WritePatchCollection(const std::string& path, const std::vector<std::string>& files)
{
  WriteAtomically(path,
    [&](const std::string& temporary)
    {
      std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
      out << "<?xml version=\"1.0\"?>\n"
             "<VTKFile type=\"vtkPartitionedDataSet\" version=\"1.0\" byte_order=\"LittleEndian\" "
             "header_type=\"UInt64\">\n  <vtkPartitionedDataSet>\n";
      for (std::size_t i = 0; i < files.size(); ++i)
      {
        out << "    <DataSet index=\"" << i << "\" file=\"" << files[i] << "\"/>\n";
      }
      out << "  </vtkPartitionedDataSet>\n</VTKFile>\n";
      out.close();
      if (!out)
      {
        throw std::runtime_error("cannot write the collection '" + path + "'");
      }
    });
}

} // namespace apv
