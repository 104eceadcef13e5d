#pragma once
// Strict YAML reading (Drake's strict loader): typed values, in-class defaults in the target
// structs, and one precise message for anything wrong: "file: path.key: reason".
// Every key a ConfigNode's owner did not read is an error when finish() is called, so a typo
// in a config file stops the program instead of being silently ignored.

#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>
#include <Eigen/Core>

namespace pgpc {

/// Bad configuration: the message names the file, the key and the reason.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ConfigNode {
 public:
  /// Loads a whole file; throws ConfigError if it is missing or not valid YAML.
  static ConfigNode load_file(const std::string& file);
  ConfigNode(YAML::Node node, std::string file, std::string path);

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  const YAML::Node& raw() const { return node_; }
  bool has(const std::string& key) const;
  bool is_sequence() const { return node_.IsSequence(); }
  std::size_t size() const { return node_.size(); }

  double number(const std::string& key) const;
  double number(const std::string& key, double fallback) const;
  int integer(const std::string& key) const;
  int integer(const std::string& key, int fallback) const;
  bool boolean(const std::string& key, bool fallback) const;
  std::string text(const std::string& key) const;
  std::string text(const std::string& key, const std::string& fallback) const;
  /// A string that must be one of `choices`.
  std::string choice(const std::string& key, const std::vector<std::string>& choices,
                     const std::string& fallback) const;
  /// A sequence of numbers with exactly `size` entries (or any size when size < 0).
  Eigen::VectorXd vector(const std::string& key, int size) const;
  Eigen::VectorXd vector(const std::string& key, int size, const Eigen::VectorXd& fallback) const;
  ConfigNode child(const std::string& key) const;
  /// Elements of a sequence child.
  std::vector<ConfigNode> children(const std::string& key) const;
  /// A sequence of scalars, each as text.
  std::vector<std::string> texts(const std::string& key) const;

  /// Throws ConfigError naming the first key present in the file but never read.
  void finish() const;
  /// Throws ConfigError("file: path.key: reason").
  [[noreturn]] void fail(const std::string& key, const std::string& reason) const;

  /// Positive, non-negative, range checks that name the key on failure.
  double positive(const std::string& key) const;
  double positive(const std::string& key, double fallback) const;
  double non_negative(const std::string& key, double fallback) const;

 private:
  YAML::Node get(const std::string& key) const;
  std::string where(const std::string& key) const;

  YAML::Node node_;
  std::string file_;
  std::string path_;
  mutable std::set<std::string> read_;
};

/// `relative` resolved against the directory of `file` (absolute paths are kept).
std::string resolve_path(const std::string& file, const std::string& relative);

}  // namespace pgpc
