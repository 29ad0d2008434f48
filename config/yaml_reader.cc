#include "config/yaml_reader.h"

#include <cmath>
#include <filesystem>

namespace vida::config {

MapReader::MapReader(const YAML::Node& node, std::string path, std::string file)
    : node_(node), path_(std::move(path)), file_(std::move(file)) {
  if (!node_.IsMap()) {
    throw ConfigError(Where(node_) + (path_.empty() ? "top level" : path_) +
                      ": must be a mapping of keys to values");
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

bool MapReader::Has(const std::string& key) const { return node_[key].IsDefined(); }

YAML::Node MapReader::Child(const std::string& key) const {
  used_.insert(key);
  return node_[key];
}

YAML::Node MapReader::Node(const std::string& key) const { return Child(key); }

double MapReader::Number(const std::string& key) const {
  const YAML::Node n = Child(key);
  if (!n.IsDefined()) Fail(key, "is required");
  if (!n.IsScalar()) Fail(key, "must be a number");
  double v;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    Fail(key, "must be a number, not '" + n.Scalar() + "'");
  }
  if (!std::isfinite(v)) Fail(key, "must be finite");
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
  try {
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    Fail(key, "must be true or false");
  }
}

std::string MapReader::String(const std::string& key) const {
  const YAML::Node n = Child(key);
  if (!n.IsDefined()) Fail(key, "is required");
  if (!n.IsScalar()) Fail(key, "must be a string");
  return n.Scalar();
}

std::string MapReader::String(const std::string& key, const std::string& fallback) const {
  return Has(key) ? String(key) : (used_.insert(key), fallback);
}

std::vector<double> MapReader::Numbers(const std::string& key) const {
  const YAML::Node n = Child(key);
  if (!n.IsDefined()) Fail(key, "is required");
  if (!n.IsSequence()) Fail(key, "must be a list of numbers");
  std::vector<double> out;
  for (const auto& e : n) {
    try {
      out.push_back(e.as<double>());
    } catch (const YAML::Exception&) {
      Fail(key, "must be a list of numbers");
    }
  }
  return out;
}

MapReader MapReader::Map(const std::string& key) const {
  const YAML::Node n = Child(key);
  if (!n.IsDefined()) Fail(key, "is required");
  if (!n.IsMap()) Fail(key, "must be a mapping of keys to values");
  return MapReader(n, KeyPath(key), file_);
}

void MapReader::EachMap(const std::string& key,
                        const std::function<void(const MapReader&)>& each) const {
  const YAML::Node n = Child(key);
  if (!n.IsDefined()) Fail(key, "is required");
  if (!n.IsSequence()) Fail(key, "must be a list");
  for (size_t i = 0; i < n.size(); ++i) {
    const std::string p = KeyPath(key) + "[" + std::to_string(i) + "]";
    if (!n[i].IsMap()) throw ConfigError(Where(n[i]) + p + ": must be a mapping of keys to values");
    each(MapReader(n[i], p, file_));
  }
}

void MapReader::Finish() const {
  for (const auto& kv : node_) {
    const std::string k = kv.first.Scalar();
    if (!used_.count(k)) {
      throw ConfigError(Where(kv.first) + KeyPath(k) + ": unknown key");
    }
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
