#include "config/config_node.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>

namespace pgpc {

ConfigNode ConfigNode::load_file(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw ConfigError(file + ": cannot open the file");
  try {
    YAML::Node root = YAML::LoadFile(file);
    if (!root.IsMap()) throw ConfigError(file + ": expected a mapping at the top level");
    return ConfigNode(root, file, "");
  } catch (const YAML::Exception& e) {
    throw ConfigError(file + ": not valid YAML: " + e.what());
  }
}

ConfigNode::ConfigNode(YAML::Node node, std::string file, std::string path)
    : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {}

std::string ConfigNode::where(const std::string& key) const {
  return file_ + ": " + (path_.empty() ? key : (key.empty() ? path_ : path_ + "." + key));
}

void ConfigNode::fail(const std::string& key, const std::string& reason) const {
  throw ConfigError(where(key) + ": " + reason);
}

bool ConfigNode::has(const std::string& key) const {
  return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

YAML::Node ConfigNode::get(const std::string& key) const {
  if (!node_.IsMap()) fail("", "expected a mapping");
  read_.insert(key);
  YAML::Node v = node_[key];
  if (!v.IsDefined() || v.IsNull()) fail(key, "required key is missing");
  return v;
}

double ConfigNode::number(const std::string& key) const {
  const YAML::Node v = get(key);
  double out = 0.0;
  if (!v.IsScalar() || !YAML::convert<double>::decode(v, out)) fail(key, "expected a number");
  if (!std::isfinite(out)) fail(key, "must be finite");
  return out;
}

double ConfigNode::number(const std::string& key, double fallback) const {
  read_.insert(key);
  return has(key) ? number(key) : fallback;
}

int ConfigNode::integer(const std::string& key) const {
  const YAML::Node v = get(key);
  long long out = 0;
  if (!v.IsScalar() || !YAML::convert<long long>::decode(v, out)) fail(key, "expected an integer");
  if (out < -2147483647LL || out > 2147483647LL) fail(key, "integer out of range");
  return static_cast<int>(out);
}

int ConfigNode::integer(const std::string& key, int fallback) const {
  read_.insert(key);
  return has(key) ? integer(key) : fallback;
}

bool ConfigNode::boolean(const std::string& key, bool fallback) const {
  read_.insert(key);
  if (!has(key)) return fallback;
  const YAML::Node v = get(key);
  bool out = false;
  if (!v.IsScalar() || !YAML::convert<bool>::decode(v, out)) fail(key, "expected true or false");
  return out;
}

std::string ConfigNode::text(const std::string& key) const {
  const YAML::Node v = get(key);
  if (!v.IsScalar()) fail(key, "expected a string");
  return v.as<std::string>();
}

std::string ConfigNode::text(const std::string& key, const std::string& fallback) const {
  read_.insert(key);
  return has(key) ? text(key) : fallback;
}

std::string ConfigNode::choice(const std::string& key, const std::vector<std::string>& choices,
                               const std::string& fallback) const {
  const std::string v = text(key, fallback);
  for (const auto& c : choices) {
    if (v == c) return v;
  }
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
  fail(key, "must be one of {" + list + "}, got '" + v + "'");
}

Eigen::VectorXd ConfigNode::vector(const std::string& key, int size) const {
  const YAML::Node v = get(key);
  if (!v.IsSequence()) fail(key, "expected a sequence of numbers");
  if (size >= 0 && static_cast<int>(v.size()) != size) {
    fail(key, "expected " + std::to_string(size) + " numbers, got " + std::to_string(v.size()));
  }
  Eigen::VectorXd out(static_cast<Eigen::Index>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) {
    double d = 0.0;
    if (!v[i].IsScalar() || !YAML::convert<double>::decode(v[i], d) || !std::isfinite(d)) {
      fail(key + "[" + std::to_string(i) + "]", "expected a finite number");
    }
    out(static_cast<Eigen::Index>(i)) = d;
  }
  return out;
}

Eigen::VectorXd ConfigNode::vector(const std::string& key, int size,
                                   const Eigen::VectorXd& fallback) const {
  read_.insert(key);
  return has(key) ? vector(key, size) : fallback;
}

ConfigNode ConfigNode::child(const std::string& key) const {
  const YAML::Node v = get(key);
  if (!v.IsMap()) fail(key, "expected a mapping");
  return ConfigNode(v, file_, path_.empty() ? key : path_ + "." + key);
}

std::vector<ConfigNode> ConfigNode::children(const std::string& key) const {
  const YAML::Node v = get(key);
  if (!v.IsSequence()) fail(key, "expected a sequence");
  std::vector<ConfigNode> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const std::string p = (path_.empty() ? key : path_ + "." + key) + "[" + std::to_string(i) + "]";
    if (!v[i].IsMap()) throw ConfigError(file_ + ": " + p + ": expected a mapping");
    out.emplace_back(v[i], file_, p);
  }
  return out;
}

void ConfigNode::finish() const {
  if (!node_.IsMap()) return;
  for (const auto& kv : node_) {
    const std::string key = kv.first.as<std::string>();
    if (read_.count(key) == 0) fail(key, "unknown key");
  }
}

double ConfigNode::positive(const std::string& key) const {
  const double v = number(key);
  if (!(v > 0.0)) fail(key, "must be > 0, got " + std::to_string(v));
  return v;
}

double ConfigNode::positive(const std::string& key, double fallback) const {
  read_.insert(key);
  return has(key) ? positive(key) : fallback;
}

double ConfigNode::non_negative(const std::string& key, double fallback) const {
  const double v = number(key, fallback);
  if (!(v >= 0.0)) fail(key, "must be >= 0, got " + std::to_string(v));
  return v;
}

std::string resolve_path(const std::string& file, const std::string& relative) {
  const std::filesystem::path p(relative);
  if (p.is_absolute()) return relative;
  return (std::filesystem::path(file).parent_path() / p).lexically_normal().string();
}

}  // namespace pgpc
