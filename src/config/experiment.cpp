#include "config/experiment.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/text.h"

namespace toi {
namespace {
// Not every overload is used by today's fields; they are the supported field types.
#pragma GCC diagnostic ignored "-Wunused-function"

std::string join_path(const std::string& prefix, const std::string& name) {
  return prefix.empty() ? name : prefix + "." + name;
}

// ---- scalar <-> text ---------------------------------------------------------
template <class T>
struct TypeName;
template <> struct TypeName<bool> { static constexpr const char* kName = "bool"; };
template <> struct TypeName<int> { static constexpr const char* kName = "int"; };
template <> struct TypeName<int64_t> { static constexpr const char* kName = "int"; };
template <> struct TypeName<float> { static constexpr const char* kName = "float"; };
template <> struct TypeName<double> { static constexpr const char* kName = "float"; };
template <> struct TypeName<std::string> { static constexpr const char* kName = "string"; };
template <> struct TypeName<std::vector<std::string>> { static constexpr const char* kName = "list of strings"; };
template <> struct TypeName<std::vector<double>> { static constexpr const char* kName = "list of floats"; };

// Parses `text` into `out`; returns false when it is not a value of that type.
bool parse_scalar(const std::string& text, bool& out) {
  static const std::set<std::string> yes{"true", "True", "TRUE", "yes", "on", "1"};
  static const std::set<std::string> no{"false", "False", "FALSE", "no", "off", "0"};
  if (yes.count(text)) return out = true, true;
  if (no.count(text)) return out = false, true;
  return false;
}
template <class I>
bool parse_integer(const std::string& text, I& out) {
  try {
    size_t used = 0;
    long long v = std::stoll(text, &used);
    if (used != text.size()) return false;
    out = static_cast<I>(v);
    return static_cast<long long>(out) == v;
  } catch (...) {
    return false;
  }
}
bool parse_scalar(const std::string& text, int& out) { return parse_integer(text, out); }
bool parse_scalar(const std::string& text, int64_t& out) { return parse_integer(text, out); }
template <class F>
bool parse_floating(const std::string& text, F& out) {
  try {
    size_t used = 0;
    double v = std::stod(text, &used);
    if (used != text.size() || !std::isfinite(v)) return false;
    out = static_cast<F>(v);
    return true;
  } catch (...) {
    return false;
  }
}
bool parse_scalar(const std::string& text, float& out) { return parse_floating(text, out); }
bool parse_scalar(const std::string& text, double& out) { return parse_floating(text, out); }
bool parse_scalar(const std::string& text, std::string& out) { return out = text, true; }

std::string quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {  // control bytes: escaped, or YAML folds them
      char esc[8];
      std::snprintf(esc, sizeof esc, "\\x%02x", static_cast<unsigned char>(c));
      out += esc;
      continue;
    }
    out += c;
  }
  return out + "\"";
}
std::string format_value(bool v) { return v ? "true" : "false"; }
std::string format_value(int v) { return std::to_string(v); }
std::string format_value(int64_t v) { return std::to_string(v); }
std::string format_value(double v) {
  std::ostringstream ss;
  ss.precision(10);
  ss << v;
  std::string s = ss.str();
  if (s.find_first_of(".eE") == std::string::npos && s.find("inf") == std::string::npos) s += ".0";
  return s;
}
std::string format_value(float v) { return format_value(static_cast<double>(v)); }
std::string format_value(const std::string& v) { return quote(v); }
std::string format_value(const std::vector<std::string>& v) {
  std::string out = "[";
  for (size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + quote(v[i]);
  return out + "]";
}
std::string format_value(const std::vector<double>& v) {
  std::string out = "[";
  for (size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + format_value(v[i]);
  return out + "]";
}

std::string choices_text(const Choices& choices) {
  std::string out;
  for (size_t i = 0; i < choices.size(); ++i) out += (i ? " | " : "") + choices[i];
  return out;
}

// ---- YAML reader ---------------------------------------------------------------
class YamlReader {
 public:
  YamlReader(const YAML::Node& node, std::string prefix, const std::string& origin)
      : node_(node), prefix_(std::move(prefix)), origin_(origin) {}

  template <class T>
  void field(const char* name, T& value, const char* /*help*/) {
    used_.insert(name);
    const YAML::Node child = node_[name];
    if (!child) return;
    read_into(child, name, value);
  }
  void choice(const char* name, std::string& value, const Choices& choices, const char* help) {
    std::string before = value;
    field(name, value, help);
    check_choice(name, value, choices, node_[name]);
  }
  template <class S>
  void section(const char* name, S& sub) {
    used_.insert(name);
    const YAML::Node child = node_[name];
    if (!child) return;
    if (!child.IsMap()) fail(child, join_path(prefix_, name) + " must be a mapping of keys");
    YamlReader reader(child, join_path(prefix_, name), origin_);
    sub.visit(reader);
    reader.check_unknown();
  }
  template <class E>
  void list(const char* name, std::vector<E>& items, const char* /*help*/) {
    used_.insert(name);
    const YAML::Node child = node_[name];
    if (!child) return;
    read_list(child, join_path(prefix_, name), origin_, items);
  }
  // A YAML list of mappings, each read over a default E (at `path`, for errors).
  template <class E>
  static void read_list(const YAML::Node& node, const std::string& path, const std::string& origin,
                        std::vector<E>& items) {
    if (node.IsNull()) return items.clear();
    if (!node.IsSequence()) throw Error(origin, node.Mark().line + 1, "expected a list of mappings for " + path);
    std::vector<E> out;
    for (const auto& item : node) {
      const std::string at = path + "[" + std::to_string(out.size()) + "]";
      if (!item.IsMap()) throw Error(origin, item.Mark().line + 1, "expected a mapping of keys for " + at);
      YamlReader reader(item, at, origin);
      out.emplace_back().visit(reader);
      reader.check_unknown();
    }
    items = std::move(out);
  }
  void check_unknown() const {
    for (auto it = node_.begin(); it != node_.end(); ++it) {
      if (!it->first.IsScalar())
        fail(it->first, "expected a key name in " + (prefix_.empty() ? std::string("the config") : prefix_) +
                            ", got a " + (it->first.IsMap() ? "mapping" : it->first.IsSequence() ? "list" : "null"));
      std::string key = it->first.Scalar();
      if (prefix_.empty() && key == "inherit") continue;
      if (!used_.count(key)) {
        std::string known;
        for (const auto& k : used_) known += (known.empty() ? "" : ", ") + k;
        fail(it->first, "unknown key '" + join_path(prefix_, key) + "' (expected one of: " + known + ")");
      }
    }
  }

 private:
  [[noreturn]] void fail(const YAML::Node& at, const std::string& what) const {
    throw Error(origin_, at.Mark().line >= 0 ? at.Mark().line + 1 : 0, what);
  }
  void check_choice(const char* name, const std::string& value, const Choices& choices,
                    const YAML::Node& at) const {
    for (const auto& c : choices)
      if (c == value) return;
    if (at) fail(at, "bad value '" + value + "' for " + join_path(prefix_, name) + " (expected " + choices_text(choices) + ")");
  }
  template <class T>
  void read_into(const YAML::Node& child, const char* name, T& value) const {
    if (!child.IsScalar()) fail(child, "expected a " + std::string(TypeName<T>::kName) + " for " + join_path(prefix_, name));
    T parsed{};
    if (!parse_scalar(child.Scalar(), parsed))
      fail(child, "expected a " + std::string(TypeName<T>::kName) + " for " + join_path(prefix_, name) + ", got '" + child.Scalar() + "'");
    value = parsed;
  }
  template <class E>
  void read_into(const YAML::Node& child, const char* name, std::vector<E>& value) const {
    if (!child.IsSequence()) fail(child, "expected a list for " + join_path(prefix_, name));
    std::vector<E> out;
    for (const auto& item : child) {
      E parsed{};
      if (!item.IsScalar() || !parse_scalar(item.Scalar(), parsed))
        fail(item, "bad list item for " + join_path(prefix_, name));
      out.push_back(parsed);
    }
    value = out;
  }

  const YAML::Node node_;
  std::string prefix_;
  const std::string& origin_;
  std::set<std::string> used_;
};

// ---- YAML writer -------------------------------------------------------------------
class YamlWriter {
 public:
  explicit YamlWriter(std::ostringstream& out, int indent = 0) : out_(out), indent_(indent) {}
  template <class T>
  void field(const char* name, const T& value, const char* help) {
    line(std::string(name) + ": " + format_value(value), help);
  }
  void choice(const char* name, const std::string& value, const Choices& choices, const char* help) {
    line(std::string(name) + ": " + format_value(value), std::string(help) + " (" + choices_text(choices) + ")");
  }
  template <class S>
  void section(const char* name, S& sub) {
    out_ << std::string(indent_, ' ') << name << ":\n";
    YamlWriter inner(out_, indent_ + 2);
    sub.visit(inner);
  }
  template <class E>
  void list(const char* name, std::vector<E>& items, const char* help) {
    if (items.empty()) return line(std::string(name) + ": []", help);
    line(std::string(name) + ":", help);
    for (auto& item : items) {  // "- " in place of the first field's indent
      std::ostringstream text;
      YamlWriter inner(text, indent_ + 4);
      item.visit(inner);
      std::string s = text.str();
      s.replace(static_cast<size_t>(indent_) + 2, 2, "- ");
      out_ << s;
    }
  }

 private:
  void line(const std::string& text, const std::string& help) {
    out_ << std::string(indent_, ' ') << text;
    if (!help.empty()) out_ << "  # " << help;
    out_ << "\n";
  }
  std::ostringstream& out_;
  int indent_;
};

// ---- --set key=value ------------------------------------------------------------------
class Overrider {
 public:
  Overrider(std::string key, std::string value) : key_(std::move(key)), value_(std::move(value)) {}
  template <class T>
  void field(const char* name, T& value, const char* /*help*/) {
    if (join_path(prefix_, name) != key_) return;
    found_ = true;
    assign(value);
  }
  void choice(const char* name, std::string& value, const Choices& choices, const char* help) {
    if (join_path(prefix_, name) != key_) return;
    for (const auto& c : choices) {
      if (c == value_) {
        found_ = true;
        value = value_;
        return;
      }
    }
    throw Error("--set " + key_ + "=" + value_ + ": bad value '" + value_ + "' (expected " + choices_text(choices) + ")");
  }
  template <class S>
  void section(const char* name, S& sub) {
    std::string saved = prefix_;
    prefix_ = join_path(prefix_, name);
    sub.visit(*this);
    prefix_ = saved;
  }
  // KEY= (empty) clears the list, KEY=[...] replaces it (YAML flow), KEY[K].field=value sets
  // one field of element K (K = the list's size appends a default element first).
  template <class E>
  void list(const char* name, std::vector<E>& items, const char* /*help*/) {
    const std::string path = join_path(prefix_, name);
    if (key_ == path) {
      found_ = true;
      if (value_.empty()) return items.clear();
      return YamlReader::read_list(parse_flow(), path, "--set " + key_, items);
    }
    if (key_.rfind(path + "[", 0) != 0) return;
    const size_t close = key_.find("].", path.size());
    size_t index = 0;
    if (close == std::string::npos || !parse_integer(key_.substr(path.size() + 1, close - path.size() - 1), index) ||
        index > items.size())
      throw Error("--set " + key_ + "=" + value_ + ": expected " + path + "[K].key with K in 0.." +
                  std::to_string(items.size()) + " (the count adds one)");
    if (index == items.size()) items.emplace_back();
    Overrider inner(key_.substr(close + 2), value_);
    items[index].visit(inner);
    if (!inner.found()) throw Error("--set " + key_ + "=" + value_ + ": unknown key '" + key_.substr(close + 2) + "' of " + path);
    found_ = true;
  }
  bool found() const { return found_; }

 private:
  template <class T>
  void assign(T& value) {
    T parsed{};
    if (!parse_scalar(value_, parsed))
      throw Error("--set " + key_ + "=" + value_ + ": expected a " + TypeName<T>::kName);
    value = parsed;
  }
  template <class E>
  void assign(std::vector<E>& value) {
    // Comma-separated list: a,b,c (empty string = empty list).
    std::vector<E> out;
    std::string item;
    std::istringstream ss(value_);
    while (std::getline(ss, item, ',')) {
      E parsed{};
      if (!parse_scalar(item, parsed))
        throw Error("--set " + key_ + "=" + value_ + ": bad list item '" + item + "'");
      out.push_back(parsed);
    }
    value = out;
  }
  YAML::Node parse_flow() const {
    try {
      return YAML::Load(value_);
    } catch (const YAML::Exception& e) {
      throw Error("--set " + key_ + "=" + value_ + ": invalid YAML: " + e.msg);
    }
  }
  std::string key_, value_, prefix_;
  bool found_ = false;
};

// ---- key lister -----------------------------------------------------------------------
class KeyLister {
 public:
  template <class T>
  void field(const char* name, T& value, const char* help) {
    keys.push_back(join_path(prefix_, name) + "  " + TypeName<T>::kName + "  " + format_value(value) + "  " + help);
  }
  void choice(const char* name, std::string& value, const Choices& choices, const char* help) {
    keys.push_back(join_path(prefix_, name) + "  " + choices_text(choices) + "  " + format_value(value) + "  " + help);
  }
  template <class S>
  void section(const char* name, S& sub) {
    std::string saved = prefix_;
    prefix_ = join_path(prefix_, name);
    sub.visit(*this);
    prefix_ = saved;
  }
  template <class E>
  void list(const char* name, std::vector<E>& items, const char* help) {
    keys.push_back(join_path(prefix_, name) + "  list of mappings  " + (items.empty() ? "[]" : "[...]") + "  " + help);
    std::string saved = prefix_;
    prefix_ = join_path(prefix_, name) + "[K]";
    E item;
    item.visit(*this);
    prefix_ = saved;
  }
  std::vector<std::string> keys;

 private:
  std::string prefix_;
};

void apply_node(ExperimentConfig& config, const YAML::Node& root, const std::string& origin) {
  if (!root || root.IsNull()) return;
  if (!root.IsMap()) throw Error(origin, 1, "expected a YAML mapping of config sections");
  YamlReader reader(root, "", origin);
  config.visit(reader);
  reader.check_unknown();
}

YAML::Node parse_yaml(const std::string& text, const std::string& origin) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw Error(origin, e.mark.line >= 0 ? e.mark.line + 1 : 0, "invalid YAML: " + e.msg);
  }
}

// model.members named by the file at `path` are relative to that file (as `inherit`); they are
// kept absolute, so that a run's config.yaml read back from its folder names the same files.
// So are data.sources' folders.
void resolve_members(ExperimentConfig& config, const YAML::Node& root, const std::string& path) {
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  auto resolve = [&](std::string& p) {
    if (!p.empty() && std::filesystem::path(p).is_relative()) p = std::filesystem::absolute(dir / p).lexically_normal().string();
  };
  auto names = [&](const char* section, const char* key) {
    return root && root.IsMap() && root[section] && root[section].IsMap() && root[section][key];
  };
  if (names("model", "members"))
    for (auto& m : config.model.members) resolve(m);
  if (names("data", "sources"))
    for (auto& s : config.data.sources) resolve(s.dir);
}

void load_into(ExperimentConfig& config, const std::string& path, int depth) {
  if (depth > 16) throw Error(path, 0, "inherit chain deeper than 16 files (a cycle?)");
  std::string text = read_file(path);
  YAML::Node root = parse_yaml(text, path);
  if (root && root.IsMap() && root["inherit"]) {
    const YAML::Node base = root["inherit"];
    if (!base.IsScalar()) throw Error(path, base.Mark().line + 1, "inherit: expected a file name");
    std::filesystem::path base_path = std::filesystem::path(path).parent_path() / base.Scalar();
    load_into(config, base_path.string(), depth + 1);
  }
  apply_node(config, root, path);
  resolve_members(config, root, path);
}

}  // namespace

ExperimentConfig load_config(const std::string& path) {
  ExperimentConfig config;
  load_into(config, path, 0);
  return config;
}

void apply_yaml(ExperimentConfig& config, const std::string& yaml_text, const std::string& origin) {
  apply_node(config, parse_yaml(yaml_text, origin), origin);
}

void apply_override(ExperimentConfig& config, const std::string& assignment) {
  size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw Error("--set '" + assignment + "': expected section.key=value");
  std::string key = assignment.substr(0, eq), value = assignment.substr(eq + 1);
  Overrider overrider(key, value);
  config.visit(overrider);
  if (!overrider.found())
    throw Error("--set '" + assignment + "': unknown key '" + key + "' (see `toi config --keys`)");
}

std::string to_yaml(const ExperimentConfig& config) {
  std::ostringstream out;
  out << "# toi experiment config (resolved)\n";
  YamlWriter writer(out);
  const_cast<ExperimentConfig&>(config).visit(writer);
  return out.str();
}

std::vector<std::string> list_keys() {
  ExperimentConfig config;
  KeyLister lister;
  config.visit(lister);
  return lister.keys;
}

}  // namespace toi
