#include "comap/core/config.hpp"

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <type_traits>
#include <utility>

#include "comap/core/result.hpp"

namespace comap {

namespace fs = std::filesystem;

std::string seed_problem(const std::string& text) {
  std::uint64_t value = 0;
  const char* end = text.data() + text.size();
  // from_chars takes no sign, no space and no "0x", and reports overflow
  // instead of wrapping as strtoull does.
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (!text.empty() && ec == std::errc{} && ptr == end) return "";
  return "expected a seed: a whole number in [0, 18446744073709551615], got '" + text + "'" +
         (ec == std::errc::result_out_of_range ? " (more than 64 bits)" : "");
}

std::uint64_t parse_seed(const std::string& text, const std::string& what) {
  if (const std::string problem = seed_problem(text); !problem.empty())
    throw Exception(ErrorCode::kInvalidArgument, what + ": " + problem);
  std::uint64_t value = 0;
  std::from_chars(text.data(), text.data() + text.size(), value);
  return value;
}

std::string format_number(double v) {
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return ec == std::errc{} ? std::string(buf, end) : std::to_string(v);
}

Check<std::string> one_of(std::vector<std::string> choices) {
  std::string words;
  for (const auto& c : choices) words += (words.empty() ? "" : ", ") + c;
  return {[choices](const std::string& v) {
            for (const auto& c : choices)
              if (c == v) return true;
            return false;
          },
          "one of: " + words};
}

namespace {

template <class T>
std::string type_words() {
  if constexpr (std::is_same_v<T, bool>) return "true or false";
  else if constexpr (std::is_integral_v<T> && std::is_unsigned_v<T>) return "a non-negative integer";
  else if constexpr (std::is_integral_v<T>) return "an integer";
  else if constexpr (std::is_floating_point_v<T>) return "a finite number";
  else return "a string";
}

std::string describe(const YAML::Node& n) {
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a mapping";
  return "nothing";
}

/// Reads a YAML mapping into a config struct, field by field, and then
/// refuses every key that no field claimed.
class YamlReader {
 public:
  YamlReader(YAML::Node node, const std::string& source, std::string prefix)
      : node_(std::move(node)), source_(source), prefix_(std::move(prefix)) {}

  template <class T>
  void field(const char* key, T& value, const Check<T>& check = any_value<T>()) {
    known_.push_back(key);
    const YAML::Node n = std::as_const(node_)[key];  // const: never inserts
    if (!n.IsDefined()) return;
    const std::string expected = type_words<T>() + (check.expected.empty() ? "" : " " + check.expected);
    T parsed{};
    if (!n.IsScalar() || !decode(n, parsed)) fail(n, key, "expected " + type_words<T>());
    if (!check.ok(parsed)) fail(n, key, "expected " + expected);
    value = parsed;
  }

  template <class S>
  void section(const char* key, S& s) {
    known_.push_back(key);
    const YAML::Node n = std::as_const(node_)[key];  // const: never inserts
    if (!n.IsDefined() || n.IsNull()) return;
    if (!n.IsMap()) fail(n, key, "expected a mapping of keys");
    YamlReader sub(n, source_, path(key));
    s.visit(sub);
    sub.finish();
  }

  void finish() const {
    const std::set<std::string> known(known_.begin(), known_.end());
    for (const auto& kv : node_) {
      const std::string key = kv.first.Scalar();
      if (known.count(key)) continue;
      std::string list;
      for (const auto& k : known_) list += (list.empty() ? "" : ", ") + k;
      throw Exception(ErrorCode::kInvalidArgument,
                      where(kv.first) + "unknown key '" + path(key) + "' (known keys" +
                          (prefix_.empty() ? "" : " of '" + prefix_ + "'") + ": " + list + ")");
    }
  }

 private:
  template <class T>
  static bool decode(const YAML::Node& n, T& out) {
    if constexpr (std::is_same_v<T, std::string>) {
      out = n.Scalar();
      return true;
    } else {
      // yaml-cpp wraps "-1" into a huge unsigned value; refuse it instead.
      if constexpr (std::is_unsigned_v<T> && !std::is_same_v<T, bool>)
        if (!n.Scalar().empty() && n.Scalar().front() == '-') return false;
      if (!YAML::convert<T>::decode(n, out)) return false;
      if constexpr (std::is_floating_point_v<T>) return std::isfinite(out);
      return true;
    }
  }

  std::string path(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }

  std::string where(const YAML::Node& n) const {
    const auto mark = n.Mark();
    return source_ + (mark.line >= 0 ? " line " + std::to_string(mark.line + 1) : "") + ": ";
  }

  [[noreturn]] void fail(const YAML::Node& n, const std::string& key, const std::string& expected) const {
    throw Exception(ErrorCode::kInvalidArgument,
                    where(n) + "key '" + path(key) + "' = " + describe(n) + ": " + expected);
  }

  YAML::Node node_;
  const std::string& source_;
  std::string prefix_;
  std::vector<std::string> known_;
};

/// Emits a config struct as YAML, in field order.
class YamlWriter {
 public:
  explicit YamlWriter(YAML::Emitter& out) : out_(out) {}

  template <class T>
  void field(const char* key, const T& value, const Check<T>& = any_value<T>()) {
    out_ << YAML::Key << key << YAML::Value;
    if constexpr (std::is_floating_point_v<T>) out_ << format_number(value);
    else out_ << value;
  }

  template <class S>
  void section(const char* key, S& s) {
    out_ << YAML::Key << key << YAML::Value << YAML::BeginMap;
    s.visit(*this);
    out_ << YAML::EndMap;
  }

 private:
  YAML::Emitter& out_;
};

void merge_node(Config& config, const YAML::Node& root, const std::string& source) {
  if (!root.IsDefined() || root.IsNull()) return;  // an empty file keeps every default
  if (!root.IsMap())
    throw Exception(ErrorCode::kInvalidArgument, source + ": expected a mapping of keys at the top, got " + describe(root));
  YamlReader reader(root, source, "");
  config.visit(reader);
  reader.finish();
}

YAML::Node parse_yaml(const std::string& text, const std::string& source) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw Exception(ErrorCode::kParseError,
                    source + " line " + std::to_string(e.mark.line + 1) + ": invalid YAML: " + e.msg);
  }
}

}  // namespace

void merge_config(Config& config, const std::string& yaml_text, const std::string& source) {
  Config updated = config;  // all or nothing: a file that fails half way changes nothing
  merge_node(updated, parse_yaml(yaml_text, source), source);
  config = std::move(updated);
}

Config parse_config(const std::string& yaml_text, const std::string& source) {
  Config config;
  merge_config(config, yaml_text, source);
  return config;
}

Config load_config(const std::string& path) {
  // A directory opens as an empty stream on Linux, which would read as an
  // empty file and run with every default.
  std::error_code ec;
  if (fs::exists(path, ec) && !fs::is_regular_file(path, ec))
    throw Exception(ErrorCode::kInvalidArgument, "config '" + path + "': not a regular file (" +
                                                     (fs::is_directory(path, ec) ? "a directory" : "a special file") +
                                                     "); expected a YAML file");
  std::ifstream in(path);
  if (!in) throw Exception(ErrorCode::kIoError, "config '" + path + "': cannot open the file");
  std::stringstream text;
  text << in.rdbuf();
  return parse_config(text.str(), "config '" + path + "'");
}

void apply_override(Config& config, const std::string& assignment) {
  const std::string source = "override '" + assignment + "'";
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw Exception(ErrorCode::kInvalidArgument, source + ": expected key.path=value");
  const std::string key_path = assignment.substr(0, eq);
  const YAML::Node value = parse_yaml(assignment.substr(eq + 1), source);

  // Build {a: {b: value}} for "a.b" and read it like a file.
  std::vector<std::string> keys;
  std::stringstream ks(key_path);
  for (std::string k; std::getline(ks, k, '.');) {
    if (k.empty()) throw Exception(ErrorCode::kInvalidArgument, source + ": empty key in '" + key_path + "'");
    keys.push_back(k);
  }
  YAML::Node root = value;
  for (auto it = keys.rbegin(); it != keys.rend(); ++it) {
    YAML::Node parent(YAML::NodeType::Map);
    parent[*it] = root;
    root = parent;
  }
  Config updated = config;
  merge_node(updated, root, source);
  config = std::move(updated);
}

std::string to_yaml(const Config& config) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  Config copy = config;  // visit() is shared with the reader, which needs mutable fields
  YamlWriter writer(out);
  copy.visit(writer);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace comap
