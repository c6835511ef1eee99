#pragma once
// Validated reading of JSON case files.
//
// A ConfigNode wraps one JSON object. Every read names its key, default and allowed range;
// the node remembers what it read so that finish() can reject unknown keys, and it writes the
// value actually used (default or given) into a parallel "resolved" tree that the run echoes
// back as resolved.json.
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace sloshsph {

// std::map-backed, so references to child objects stay valid while siblings are added.
using Json = nlohmann::json;

// A problem in the case file. path is the JSON path ("/sph/dx"); the message says what was
// expected.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& path, const std::string& what)
      : std::runtime_error(path + ": " + what), path_(path) {}
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

struct Range {
  double low = -std::numeric_limits<double>::infinity();
  double high = std::numeric_limits<double>::infinity();
  bool low_open = false;
  bool high_open = false;

  static Range any() { return {}; }
  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
  static Range non_negative() {
    return {0.0, std::numeric_limits<double>::infinity(), false, false};
  }
  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }
  static Range at_least(double lo) {
    return {lo, std::numeric_limits<double>::infinity(), false, false};
  }
  bool contains(double v) const;
  std::string describe() const;
};

class ConfigNode {
 public:
  // source must outlive the node; resolved receives what was used.
  ConfigNode(const Json& source, Json& resolved, std::string path);

  const std::string& path() const { return path_; }
  bool has(const std::string& key) const;

  double number(const std::string& key, double fallback, Range range = Range::any());
  double required_number(const std::string& key, Range range = Range::any());
  long long integer(const std::string& key, long long fallback, Range range = Range::any());
  bool boolean(const std::string& key, bool fallback);
  std::string text(const std::string& key, const std::string& fallback);
  std::string required_text(const std::string& key);
  std::string choice(const std::string& key, const std::string& fallback,
                     const std::vector<std::string>& allowed);
  // A fixed-length list of numbers (e.g. a vector); size 0 accepts any length.
  std::vector<double> numbers(const std::string& key, const std::vector<double>& fallback,
                              std::size_t size = 0, Range range = Range::any());
  std::vector<double> required_numbers(const std::string& key, std::size_t size = 0,
                                       Range range = Range::any());
  // Sub-object; an absent key reads as an empty object (all defaults).
  ConfigNode child(const std::string& key);
  // Array of objects (e.g. phases). Absent reads as empty.
  std::vector<ConfigNode> children(const std::string& key);
  // Raw JSON for sections parsed elsewhere, marked as used.
  const Json& raw(const std::string& key);

  // Record a derived value (not read from the case) in the resolved tree.
  void derived(const std::string& key, const Json& value);
  // Throws ConfigError naming the first key that was never read.
  void finish() const;

 private:
  const Json* lookup(const std::string& key);
  std::string key_path(const std::string& key) const { return path_ + "/" + key; }
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  double checked_number(const std::string& key, const Json& v, Range range) const;

  const Json& source_;
  Json& resolved_;
  std::string path_;
  std::set<std::string> used_;
};

// Apply a command-line override "a.b.c=value". The value is parsed as JSON when it can be
// (numbers, true/false, lists), and taken as a string otherwise.
void apply_override(Json& document, const std::string& assignment);

// Parse a file, reporting syntax errors with the file name and position.
Json load_json_file(const std::string& filename);

}  // namespace sloshsph
