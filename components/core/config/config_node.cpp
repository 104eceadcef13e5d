#include "config/config_node.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <system_error>
#include <vector>

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/parser.h>

namespace pgpc {

namespace {

/// Largest config file read [bytes]: every shipped one is a few kilobytes.
constexpr std::uintmax_t kMaxConfigBytes = 1 << 20;

/// Walks the parser's events and refuses a key that appears twice in one mapping (yaml-cpp's
/// node API would keep the first silently, Python's yaml the last: a file must mean one thing)
/// and a file of more than one document.
class DuplicateKeyCheck : public YAML::EventHandler {
 public:
  explicit DuplicateKeyCheck(std::string file) : file_(std::move(file)) {}

  void OnDocumentStart(const YAML::Mark&) override {
    if (++documents_ > 1) throw ConfigError(file_ + ": more than one YAML document");
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override { node(mark, nullptr); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override { node(mark, nullptr); }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                const std::string& value) override {
    node(mark, &value);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    node(mark, nullptr);
    levels_.emplace_back();
    levels_.back().map = false;
  }
  void OnSequenceEnd() override { levels_.pop_back(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {
    node(mark, nullptr);
    levels_.emplace_back();
    levels_.back().map = true;
  }
  void OnMapEnd() override { levels_.pop_back(); }

 private:
  struct Level {
    bool map = false;
    bool expect_key = true;
    std::string key;                   // the key whose value is being read
    std::map<std::string, int> lines;  // key -> line (1-based)
    int index = 0;                     // sequence: the element being read
  };

  std::string path() const {
    std::string out;
    for (std::size_t i = 0; i + 1 < levels_.size(); ++i) {
      const Level& l = levels_[i];
      if (l.map) {
        out += (out.empty() ? "" : ".") + l.key;
      } else {
        out += "[" + std::to_string(l.index - 1) + "]";
      }
    }
    return out;
  }

  void node(const YAML::Mark& mark, const std::string* scalar) {
    if (levels_.empty()) return;
    Level& l = levels_.back();
    if (!l.map) {
      ++l.index;
      return;
    }
    if (!l.expect_key) {
      l.expect_key = true;
      return;
    }
    l.expect_key = false;
    l.key = scalar ? *scalar : std::string("<complex key>");
    if (!scalar) return;
    const auto [at, inserted] = l.lines.emplace(*scalar, mark.line + 1);
    if (!inserted) {
      const std::string where = path();
      throw ConfigError(file_ + ": " + (where.empty() ? "" : where + ".") + *scalar +
                        ": duplicate key (lines " + std::to_string(at->second) + " and " +
                        std::to_string(mark.line + 1) + "); a key may appear once");
    }
  }

  std::string file_;
  std::vector<Level> levels_;
  int documents_ = 0;
};

}  // namespace

ConfigNode ConfigNode::load_file(const std::string& file) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) {
    throw ConfigError(file + ": is a directory, expected a file");
  }
  if (!std::filesystem::exists(file, ec)) throw ConfigError(file + ": no such file");
  if (!std::filesystem::is_regular_file(file, ec)) {
    throw ConfigError(file + ": not a regular file");
  }
  const std::uintmax_t size = std::filesystem::file_size(file, ec);
  if (ec) throw ConfigError(file + ": cannot read its size: " + ec.message());
  if (size == 0) throw ConfigError(file + ": the file is empty");
  if (size > kMaxConfigBytes) {
    throw ConfigError(file + ": " + std::to_string(size) +
                      " bytes, more than a config file may have (" +
                      std::to_string(kMaxConfigBytes) + ")");
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ConfigError(file + ": cannot open the file");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (text.find('\0') != std::string::npos) {
    throw ConfigError(file + ": not a text file (it holds NUL bytes)");
  }
  try {
    {
      std::istringstream events(text);
      YAML::Parser parser(events);
      DuplicateKeyCheck check(file);
      while (parser.HandleNextDocument(check)) {
      }
    }
    YAML::Node root = YAML::Load(text);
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

std::vector<std::string> ConfigNode::texts(const std::string& key) const {
  const YAML::Node v = get(key);
  if (!v.IsSequence()) fail(key, "expected a sequence");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i].IsScalar()) fail(key + "[" + std::to_string(i) + "]", "expected a text");
    out.push_back(v[i].as<std::string>());
  }
  return out;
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
