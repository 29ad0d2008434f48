#include "config/yaml_reader.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "engine/common/format.h"

namespace vida::config {

namespace {}  // namespace

MapReader::MapReader(const YAML::Node& node, std::string path, std::string file)
    : node_(node), path_(std::move(path)), file_(std::move(file)) {
  if (!node_.IsMap()) {
    throw ConfigError(Where(node_) + (path_.empty() ? "top level" : path_) +
                      ": must be a mapping of keys to values");
  }
  // yaml-cpp keeps a repeated key and lookups see only the first, so a second `integrator:`
  // would be ignored without a word. Every map is read through here.
  std::map<std::string, int> seen;  // key -> 1-based line
  for (const auto& kv : node_) {
    if (!kv.first.IsScalar()) continue;  // Finish() names it
    const int line = kv.first.Mark().line + 1;
    const auto [it, fresh] = seen.emplace(kv.first.Scalar(), line);
    if (!fresh) {
      throw ConfigError(Where(kv.first) + KeyPath(kv.first.Scalar()) +
                        ": duplicate key (given at lines " + std::to_string(it->second) + " and " +
                        std::to_string(line) + ")");
    }
  }
}

std::string MapReader::KeyPath(const std::string& key) const {
  if (key.empty()) return path_.empty() ? "top level" : path_;
  return path_.empty() ? key : path_ + "." + key;
}

std::string MapReader::Where(const YAML::Node& n) const {
  std::string w = file_;
  if (n.IsDefined() && n.Mark().line >= 0) w += ":" + std::to_string(n.Mark().line + 1);
  return w + ": ";
}

void MapReader::Fail(const std::string& key, const std::string& message) const {
  const YAML::Node n = key.empty() ? node_ : (node_[key].IsDefined() ? node_[key] : node_);
  throw ConfigError(Where(n) + KeyPath(key) + ": " + message);
}

void MapReader::FailAt(const std::string& subpath, const std::string& message) const {
  YAML::Node n = node_;
  size_t i = 0;
  while (i < subpath.size()) {
    size_t j = subpath.find_first_of(".[", i);
    const std::string key = subpath.substr(i, j == std::string::npos ? std::string::npos : j - i);
    if (!key.empty()) {
      if (!n.IsMap() || !n[key].IsDefined()) break;
      n = n[key];
    }
    if (j == std::string::npos) break;
    if (subpath[j] == '[') {
      const size_t close = subpath.find(']', j);
      const size_t idx = std::stoul(subpath.substr(j + 1, close - j - 1));
      if (!n.IsSequence() || idx >= n.size()) break;
      n = n[idx];
      j = close + 1;
      if (j < subpath.size() && subpath[j] == '.') ++j;
      i = j;
    } else {
      i = j + 1;
    }
  }
  throw ConfigError(Where(n) + KeyPath(subpath) + ": " + message);
}

bool MapReader::Has(const std::string& key) const {
  known_.insert(key);
  return node_[key].IsDefined();
}

YAML::Node MapReader::Child(const std::string& key) const {
  used_.insert(key);
  return node_[key];
}

YAML::Node MapReader::Node(const std::string& key) const { return Child(key); }

std::string MapReader::Nearest(const std::string& key,
                               const std::set<std::string>& candidates) const {
  std::string best;
  size_t best_d = 3;
  for (const std::string& c : candidates) {
    const size_t d = EditDistance(key, c);
    if (d > 0 && d < best_d) best = c, best_d = d;
  }
  return best;
}

void MapReader::Missing(const std::string& key) const {
  std::set<std::string> given;
  for (const auto& kv : node_)
    if (kv.first.IsScalar() && !used_.count(kv.first.Scalar())) given.insert(kv.first.Scalar());
  const std::string near = Nearest(key, given);
  if (near.empty()) Fail(key, "is required");
  FailAt(near, "unknown key, did you mean `" + key + "`? (" + KeyPath(key) + " is required)");
}

// Every number read from YAML passes here, so no key can let an infinity or a NaN through.
double MapReader::Number(const std::string& key) const {
  const YAML::Node n = Child(key);
  if (!n.IsDefined()) Missing(key);
  if (!n.IsScalar()) Fail(key, "must be a number");
  double v;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    Fail(key, "must be a number, not '" + n.Scalar() + "'");
  }
  if (!std::isfinite(v)) Fail(key, "must be finite, not '" + n.Scalar() + "'");
  return v;
}

double MapReader::Number(const std::string& key, double fallback) const {
  return Has(key) ? Number(key) : (used_.insert(key), fallback);
}

int MapReader::Integer(const std::string& key) const {
  const double v = Number(key);
  if (v != std::floor(v) || std::abs(v) > 1e9) Fail(key, "must be an integer");
  return static_cast<int>(v);
}

int MapReader::Integer(const std::string& key, int fallback) const {
  return Has(key) ? Integer(key) : (used_.insert(key), fallback);
}

bool MapReader::Bool(const std::string& key, bool fallback) const {
  if (!Has(key)) return used_.insert(key), fallback;
  const YAML::Node n = Child(key);
  if (!n.IsScalar()) Fail(key, "must be true or false");
  try {
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    Fail(key, "must be true or false");
  }
}

std::string MapReader::String(const std::string& key) const {
  const YAML::Node n = Child(key);
  if (!n.IsDefined()) Missing(key);
  if (!n.IsScalar()) Fail(key, "must be a string");
  return n.Scalar();
}

std::string MapReader::String(const std::string& key, const std::string& fallback) const {
  return Has(key) ? String(key) : (used_.insert(key), fallback);
}

std::vector<double> MapReader::Numbers(const std::string& key) const {
  const YAML::Node n = Child(key);
  if (!n.IsDefined()) Missing(key);
  if (!n.IsSequence()) Fail(key, "must be a list of numbers");
  std::vector<double> out;
  for (size_t i = 0; i < n.size(); ++i) {
    const std::string at = key + "[" + std::to_string(i) + "]";
    if (!n[i].IsScalar()) FailAt(at, "must be a number");
    double v;
    try {
      v = n[i].as<double>();
    } catch (const YAML::Exception&) {
      FailAt(at, "must be a number, not '" + n[i].Scalar() + "'");
    }
    if (!std::isfinite(v)) FailAt(at, "must be finite, not '" + n[i].Scalar() + "'");
    out.push_back(v);
  }
  return out;
}

std::vector<std::vector<double>> MapReader::NumberRows(const std::string& key, size_t width,
                                                       const std::string& what) const {
  const YAML::Node n = Child(key);
  if (!n.IsDefined()) Missing(key);
  if (!n.IsSequence()) Fail(key, "must be a list of " + what);
  std::vector<std::vector<double>> out;
  for (size_t i = 0; i < n.size(); ++i) {
    const std::string at = key + "[" + std::to_string(i) + "]";
    if (!n[i].IsSequence() || n[i].size() != width) FailAt(at, "must be " + what);
    std::vector<double> r;
    for (size_t k = 0; k < width; ++k) {
      const YAML::Node e = n[i][k];
      const std::string ek = at + "[" + std::to_string(k) + "]";
      if (!e.IsScalar()) FailAt(ek, "must be a number (each element is " + what + ")");
      double v;
      try {
        v = e.as<double>();
      } catch (const YAML::Exception&) {
        FailAt(ek, "must be a number, not '" + e.Scalar() + "'");
      }
      if (!std::isfinite(v)) FailAt(ek, "must be finite, not '" + e.Scalar() + "'");
      r.push_back(v);
    }
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<std::string> MapReader::Strings(const std::string& key) const {
  const YAML::Node n = Child(key);
  if (!n.IsDefined()) Missing(key);
  if (!n.IsSequence()) Fail(key, "must be a list of names");
  std::vector<std::string> out;
  for (size_t i = 0; i < n.size(); ++i) {
    if (!n[i].IsScalar())
      FailAt(key + "[" + std::to_string(i) + "]", "must be a name, not a list or a mapping");
    out.push_back(n[i].Scalar());
  }
  return out;
}

void MapReader::CheckRange(const std::string& key, double v, double lo, double hi,
                           const std::string& unit) const {
  if (v >= lo && v <= hi) return;
  Fail(key, "must be in [" + Num(lo, 10) + ", " + Num(hi, 10) + "]" +
                (unit.empty() ? "" : " " + unit) + ", got " + Num(v, 10));
}

MapReader MapReader::Map(const std::string& key) const {
  const YAML::Node n = Child(key);
  if (!n.IsDefined()) Missing(key);
  if (!n.IsMap()) Fail(key, "must be a mapping of keys to values");
  return MapReader(n, KeyPath(key), file_);
}

void MapReader::EachMap(const std::string& key,
                        const std::function<void(const MapReader&)>& each) const {
  const YAML::Node n = Child(key);
  if (!n.IsDefined()) Missing(key);
  if (!n.IsSequence()) Fail(key, "must be a list");
  for (size_t i = 0; i < n.size(); ++i) {
    const std::string p = KeyPath(key) + "[" + std::to_string(i) + "]";
    if (!n[i].IsMap()) throw ConfigError(Where(n[i]) + p + ": must be a mapping of keys to values");
    each(MapReader(n[i], p, file_));
  }
}

void MapReader::Finish() const {
  std::set<std::string> known = used_;
  known.insert(known_.begin(), known_.end());
  for (const auto& kv : node_) {
    if (!kv.first.IsScalar())
      throw ConfigError(Where(kv.first) + KeyPath("") + ": keys must be plain names");
    const std::string k = kv.first.Scalar();
    if (used_.count(k)) continue;
    const std::string near = Nearest(k, known);
    throw ConfigError(Where(kv.first) + KeyPath(k) + ": unknown key" +
                      (near.empty() ? "" : ", did you mean `" + near + "`?"));
  }
}

YAML::Node LoadYamlText(const std::string& text, const std::string& path) {
  try {
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(path + ":" + std::to_string(e.mark.line + 1) + ": invalid YAML: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": cannot read: " + e.msg);
  }
}

YAML::Node LoadYamlFile(const std::string& path) {
  if (!std::filesystem::exists(path)) throw ConfigError(path + ": no such file");
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(path + ":" + std::to_string(e.mark.line + 1) + ": invalid YAML: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": cannot read: " + e.msg);
  }
}

}  // namespace vida::config
