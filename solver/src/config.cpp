#include "sloshsph/config.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

namespace sloshsph {

bool Range::contains(double v) const {
  if (!std::isfinite(v)) return false;
  if (low_open ? !(v > low) : !(v >= low)) return false;
  if (high_open ? !(v < high) : !(v <= high)) return false;
  return true;
}

std::string Range::describe() const {
  std::ostringstream s;
  const bool low_inf = std::isinf(low), high_inf = std::isinf(high);
  if (low_inf && high_inf) return "a finite number";
  if (high_inf) {
    s << "a number " << (low_open ? "> " : ">= ") << low;
  } else if (low_inf) {
    s << "a number " << (high_open ? "< " : "<= ") << high;
  } else {
    s << "a number in " << (low_open ? "(" : "[") << low << ", " << high << (high_open ? ")" : "]");
  }
  return s.str();
}

ConfigNode::ConfigNode(const Json& source, Json& resolved, std::string path)
    : source_(source), resolved_(resolved), path_(std::move(path)) {
  if (!source_.is_object()) {
    throw ConfigError(path_.empty() ? "/" : path_,
                      std::string("expected an object, got ") + source_.type_name());
  }
  if (!resolved_.is_object()) resolved_ = Json::object();
}

bool ConfigNode::has(const std::string& key) const {
  return source_.contains(key);
}

const Json* ConfigNode::lookup(const std::string& key) {
  used_.insert(key);
  auto it = source_.find(key);
  if (it == source_.end()) return nullptr;
  // A null would otherwise read as "the default" without a word; leaving the key out says so.
  if (it->is_null()) fail(key, "null is not a value: leave the key out for its default");
  return &*it;
}

void ConfigNode::fail(const std::string& key, const std::string& what) const {
  throw ConfigError(key_path(key), what);
}

double ConfigNode::checked_number(const std::string& key, const Json& v, Range range) const {
  if (!v.is_number())
    fail(key, std::string("expected ") + range.describe() + ", got " + v.type_name());
  const double x = v.get<double>();
  if (!range.contains(x)) {
    std::ostringstream s;
    s << "expected " << range.describe() << ", got " << x;
    fail(key, s.str());
  }
  return x;
}

double ConfigNode::number(const std::string& key, double fallback, Range range) {
  const Json* v = lookup(key);
  const double x = v ? checked_number(key, *v, range) : fallback;
  resolved_[key] = x;
  return x;
}

double ConfigNode::required_number(const std::string& key, Range range) {
  const Json* v = lookup(key);
  if (!v) fail(key, "required: " + range.describe());
  return number(key, 0.0, range);
}

long long ConfigNode::integer(const std::string& key, long long fallback, Range range) {
  const Json* v = lookup(key);
  long long x = fallback;
  if (v) {
    if (!v->is_number_integer()) fail(key, std::string("expected an integer, got ") + v->dump());
    x = v->get<long long>();
    if (!range.contains(static_cast<double>(x))) {
      fail(key,
           "expected an integer, " + range.describe().substr(2) + ", got " + std::to_string(x));
    }
  }
  resolved_[key] = x;
  return x;
}

bool ConfigNode::boolean(const std::string& key, bool fallback) {
  const Json* v = lookup(key);
  bool x = fallback;
  if (v) {
    if (!v->is_boolean()) fail(key, std::string("expected true or false, got ") + v->dump());
    x = v->get<bool>();
  }
  resolved_[key] = x;
  return x;
}

std::string ConfigNode::text(const std::string& key, const std::string& fallback) {
  const Json* v = lookup(key);
  std::string x = fallback;
  if (v) {
    if (!v->is_string()) fail(key, std::string("expected a string, got ") + v->dump());
    x = v->get<std::string>();
  }
  resolved_[key] = x;
  return x;
}

std::string ConfigNode::required_text(const std::string& key) {
  if (!lookup(key)) fail(key, "required: a string");
  return text(key, "");
}

std::string ConfigNode::choice(const std::string& key, const std::string& fallback,
                               const std::vector<std::string>& allowed) {
  const std::string x = text(key, fallback);
  for (const auto& a : allowed) {
    if (a == x) return x;
  }
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "\"" : ", \"") + a + "\"";
  fail(key, "expected one of " + list + ", got \"" + x + "\"");
}

std::vector<double> ConfigNode::numbers(const std::string& key, const std::vector<double>& fallback,
                                        std::size_t size, Range range) {
  const Json* v = lookup(key);
  std::vector<double> x = fallback;
  if (v) {
    if (!v->is_array()) fail(key, std::string("expected a list of numbers, got ") + v->type_name());
    if (size != 0 && v->size() != size) {
      fail(key, "expected a list of " + std::to_string(size) + " numbers, got " +
                    std::to_string(v->size()));
    }
    x.clear();
    for (std::size_t i = 0; i < v->size(); ++i) {
      x.push_back(checked_number(key + "/" + std::to_string(i), (*v)[i], range));
    }
  }
  resolved_[key] = x;
  return x;
}

std::vector<double> ConfigNode::required_numbers(const std::string& key, std::size_t size,
                                                 Range range) {
  if (!lookup(key)) fail(key, "required: a list of numbers");
  return numbers(key, {}, size, range);
}

ConfigNode ConfigNode::child(const std::string& key) {
  const Json* v = lookup(key);
  if (!v) {
    static const Json empty_object = Json::object();  // immutable: safe to share
    resolved_[key] = Json::object();
    return ConfigNode(empty_object, resolved_[key], key_path(key));
  }
  if (!v->is_object()) fail(key, std::string("expected an object, got ") + v->type_name());
  resolved_[key] = Json::object();
  return ConfigNode(*v, resolved_[key], key_path(key));
}

std::vector<ConfigNode> ConfigNode::children(const std::string& key) {
  const Json* v = lookup(key);
  std::vector<ConfigNode> out;
  if (!v) {
    resolved_[key] = Json::array();
    return out;
  }
  if (!v->is_array()) fail(key, std::string("expected a list of objects, got ") + v->type_name());
  Json& dst = resolved_[key];
  dst = Json::array();
  for (std::size_t i = 0; i < v->size(); ++i) dst.push_back(Json::object());
  for (std::size_t i = 0; i < v->size(); ++i) {
    out.emplace_back((*v)[i], dst[i], key_path(key) + "/" + std::to_string(i));
  }
  return out;
}

const Json& ConfigNode::raw(const std::string& key) {
  const Json* v = lookup(key);
  static const Json null_value;  // constant, never written: not shared mutable state
  if (!v) return null_value;
  resolved_[key] = *v;
  return *v;
}

void ConfigNode::derived(const std::string& key, const Json& value) {
  resolved_[key] = value;
}

void ConfigNode::finish() const {
  for (auto it = source_.begin(); it != source_.end(); ++it) {
    if (!used_.count(it.key())) {
      std::string known;
      for (const auto& k : used_) known += (known.empty() ? "" : ", ") + k;
      throw ConfigError(key_path(it.key()),
                        "unknown key (known keys here: " + (known.empty() ? "none" : known) + ")");
    }
  }
}

void apply_override(Json& document, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError("--set " + assignment, "expected path.to.key=value");
  }
  const std::string path = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  Json value;
  try {
    value = Json::parse(text);
  } catch (const Json::parse_error&) {
    value = text;
  }
  Json* node = &document;
  Json* parent = nullptr;
  std::string json_path, last_part;
  std::size_t start = 0;
  while (true) {
    const auto dot = path.find('.', start);
    const std::string part =
        path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    json_path += "/" + part;
    if (part.empty()) throw ConfigError(json_path, "empty key in --set " + assignment);
    if (node->is_array()) {
      std::size_t index = 0;
      try {
        index = std::stoul(part);
      } catch (const std::exception&) {
        throw ConfigError(json_path, "expected a list index");
      }
      if (index >= node->size()) throw ConfigError(json_path, "list index out of range");
      parent = node;
      node = &(*node)[index];
    } else {
      if (!node->is_object()) *node = Json::object();
      parent = node;
      node = &(*node)[part];
    }
    last_part = part;
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  if (value.is_null()) {  // --set key=null takes the key out: its default applies
    if (!parent->is_object()) throw ConfigError(json_path, "null cannot replace a list element");
    parent->erase(last_part);
    return;
  }
  *node = value;
}

Json load_json_file(const std::string& filename) {
  std::ifstream in(filename);
  if (!in) throw ConfigError(filename, "cannot open case file");
  try {
    return Json::parse(in, nullptr, true, /*ignore_comments=*/true);
  } catch (const Json::parse_error& e) {
    throw ConfigError(filename, std::string("not valid JSON: ") + e.what());
  }
}

}  // namespace sloshsph
