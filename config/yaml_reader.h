// Reading YAML into plain option structs with errors that name the file, line and key path
// ("configs/demo.yaml:12: model.pipe.span: must be > 0"). Unknown keys are errors.
//
// Inside config/ a fault throws ConfigError; the public Load* functions catch it and return
// an Expected, so nothing above config/ sees an exception.
#pragma once

#include <yaml-cpp/yaml.h>

#include <functional>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/common/edit_distance.h"

namespace vida::config {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A YAML map under a key path. Each accessor marks its key as used; Finish() rejects the
// keys nobody asked for.
class MapReader {
 public:
  MapReader(const YAML::Node& node, std::string path, std::string file);

  // Whether `key` is given; it counts as a known key for Finish's suggestions.
  bool Has(const std::string& key) const;
  double Number(const std::string& key) const;
  double Number(const std::string& key, double fallback) const;
  int Integer(const std::string& key) const;
  int Integer(const std::string& key, int fallback) const;
  bool Bool(const std::string& key, bool fallback) const;
  std::string String(const std::string& key) const;
  std::string String(const std::string& key, const std::string& fallback) const;
  // Every number is finite; an element that is not a number is named by its index.
  std::vector<double> Numbers(const std::string& key) const;
  // A list of lists of `width` numbers each, such as [[gap, COR], ...]; `what` names one
  // ("[gap, COR]") in errors.
  std::vector<std::vector<double>> NumberRows(const std::string& key, size_t width,
                                              const std::string& what) const;
  // A list of strings (scalars).
  std::vector<std::string> Strings(const std::string& key) const;
  // `v` must lie in [lo, hi]; else a keyed error "must be in [lo, hi] <unit>, got v".
  void CheckRange(const std::string& key, double v, double lo, double hi,
                  const std::string& unit) const;
  MapReader Map(const std::string& key) const;
  // Calls `each` with a reader and key path for every element of a sequence of maps.
  void EachMap(const std::string& key, const std::function<void(const MapReader&)>& each) const;
  // The raw node (marks the key used).
  YAML::Node Node(const std::string& key) const;

  // Throws a ConfigError for `key` (or for this map when key is empty).
  [[noreturn]] void Fail(const std::string& key, const std::string& message) const;
  // Throws a ConfigError at a dotted sub-path such as "supports[1].node", with the line of
  // the deepest part of it that exists.
  [[noreturn]] void FailAt(const std::string& subpath, const std::string& message) const;
  // Rejects every key nobody asked for, suggesting the nearest known one ("unknown key,
  // did you mean `records`?").
  void Finish() const;

  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }

 private:
  YAML::Node Child(const std::string& key) const;
  std::string KeyPath(const std::string& key) const;
  std::string Where(const YAML::Node& n) const;
  // Throws "is required", naming a given key that looks like a misspelling of it.
  [[noreturn]] void Missing(const std::string& key) const;
  // The given or asked-for key nearest to `key` (edit distance <= 2), or "".
  std::string Nearest(const std::string& key, const std::set<std::string>& candidates) const;

  YAML::Node node_;
  std::string path_, file_;
  mutable std::set<std::string> used_;   // keys read
  mutable std::set<std::string> known_;  // keys asked about with Has()
};

// Loads a YAML file; throws ConfigError naming the file (and line) when it cannot.
YAML::Node LoadYamlFile(const std::string& path);

// Parses YAML text; `path` names it in errors.
YAML::Node LoadYamlText(const std::string& text, const std::string& path);

}  // namespace vida::config
