#pragma once
// The DataSet entries of a .pvd index: plain XML, so a regular expression over its DataSet
// lines is all a test needs.
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace sloshsph::viz::testing {

inline std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct PvdEntry {
  double time;
  std::string file;
  std::string phase;
  std::string time_text;  // as written
};

inline std::vector<PvdEntry> pvd_entries(const std::string& text) {
  std::vector<PvdEntry> entries;
  const std::regex dataset(R"re(<DataSet timestep="([^"]+)"[^>]*file="([^"]+)" phase="([^"]*)")re");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), dataset);
       it != std::sregex_iterator(); ++it) {
    entries.push_back({std::stod((*it)[1]), (*it)[2], (*it)[3], (*it)[1]});
  }
  return entries;
}

}  // namespace sloshsph::viz::testing
