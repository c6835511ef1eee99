#pragma once
// Walks a subcommand's arguments: options that take a value, flags, and one case file.
#include <string>
#include <vector>

#include "sloshsph/config.hpp"

namespace sloshsph::app {

class ArgumentCursor {
 public:
  explicit ArgumentCursor(const std::vector<std::string>& args) : args_(args) {}
  // Moves to the next argument; false past the last.
  bool next() { return ++position_ <= args_.size(); }
  const std::string& current() const { return args_[position_ - 1]; }
  // The value that follows the current option.
  const std::string& value() {
    if (position_ >= args_.size()) throw ConfigError(current(), "expects a value");
    return args_[position_++];
  }
  // The current argument as the one positional word (the case file): anything else that
  // looks like an option is unknown, and a second word is one too many.
  void take_positional(std::string& target) const {
    const std::string& arg = current();
    if (!arg.empty() && arg[0] == '-')
      throw ConfigError(arg, "unknown option (see sloshsph --help)");
    if (!target.empty()) throw ConfigError(arg, "only one case file expected");
    target = arg;
  }

 private:
  const std::vector<std::string>& args_;
  std::size_t position_ = 0;
};

}  // namespace sloshsph::app
