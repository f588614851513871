#include "rwbc/config/yaml_node.hpp"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace rwbc::config::yaml {

namespace {

// yaml-cpp returns an invalid "zombie" node for a missing key, which throws on every use but
// IsDefined(); replace it with a valid, undefined node.
YAML::Node Defined(const YAML::Node& n) {
  return n.IsDefined() ? n : YAML::Node(YAML::NodeType::Undefined);
}

bool IsNumber(const YAML::Node& node) {
  if (!node.IsScalar()) return false;
  double value = 0.0;
  return YAML::convert<double>::decode(node, value);
}

std::string Line(const Node& n) {
  if (n.node.IsDefined() && n.node.Mark().line >= 0) {
    return " (line " + std::to_string(n.node.Mark().line + 1) + ")";
  }
  return "";
}

std::string Where(const Node& n) {
  return (n.file != nullptr ? *n.file : std::string("<text>")) + ": " +
         (n.path.empty() ? "<document>" : n.path);
}

}  // namespace

Node Node::Key(const std::string& key) const {
  const YAML::Node& n = node;
  return {Defined(n[key]), file, path.empty() ? key : path + "." + key};
}

Node Node::Index(std::size_t i) const {
  const YAML::Node& n = node;
  return {Defined(n[i]), file, path + "[" + std::to_string(i) + "]"};
}

bool Node::Has(const std::string& key) const {
  const YAML::Node& n = node;
  return n.IsMap() && n[key].IsDefined();
}

std::string Show(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "null";
  if (node.IsScalar()) return IsNumber(node) ? node.Scalar() : "\"" + node.Scalar() + "\"";
  YAML::Emitter out;
  out.SetSeqFormat(YAML::Flow);
  out.SetMapFormat(YAML::Flow);
  out << node;
  return out.c_str();
}

void Fail(const Node& n, const std::string& expected) {
  throw ConfigError(Where(n) + " = " + Show(n.node) + ": " + expected + Line(n));
}

void FailAt(const Node& n, const std::string& problem) {
  throw ConfigError(Where(n) + ": " + problem + Line(n));
}

void ExpectMap(const Node& n, std::initializer_list<std::string_view> allowed) {
  if (!n.node.IsMap()) Fail(n, "expected a map");
  for (const auto& kv : n.node) {
    const std::string key = kv.first.as<std::string>();
    bool known = false;
    std::string list;
    for (const std::string_view a : allowed) {
      known = known || key == a;
      list += (list.empty() ? "" : ", ") + std::string(a);
    }
    if (!known)
      FailAt({kv.first, n.file, n.path.empty() ? key : n.path + "." + key},
             "unknown key (expected one of: " + list + ")");
  }
}

void ExpectSequence(const Node& n) {
  if (!n.node.IsSequence()) Fail(n, "expected a sequence");
}

Node Required(const Node& n, const std::string& key) {
  if (!n.Has(key)) FailAt(n, "missing key \"" + key + "\"");
  return n.Key(key);
}

double Number(const Node& n, const std::string& expected) {
  double value = 0.0;
  if (!n.node.IsScalar() || !YAML::convert<double>::decode(n.node, value) ||
      !std::isfinite(value)) {
    Fail(n, expected);
  }
  return value;
}

std::int64_t Integer(const Node& n, std::int64_t min, std::int64_t max) {
  std::int64_t v = 0;
  if (!n.node.IsScalar() || !YAML::convert<std::int64_t>::decode(n.node, v) || v < min || v > max) {
    Fail(n, "expected an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
  }
  return v;
}

bool Bool(const Node& n) {
  bool v = false;
  if (!n.node.IsScalar() || !YAML::convert<bool>::decode(n.node, v)) {
    Fail(n, "expected true or false");
  }
  return v;
}

std::string String(const Node& n) {
  if (!n.node.IsScalar() || n.node.Scalar().empty()) Fail(n, "expected a non-empty string");
  return n.node.Scalar();
}

Node LoadDocument(const std::string& text, const std::string& file) {
  try {
    return {YAML::Load(text), nullptr, ""};
  } catch (const YAML::Exception& e) {
    std::ostringstream out;
    out << file << ": YAML syntax error at line " << e.mark.line + 1 << ", column "
        << e.mark.column + 1 << ": " << e.msg;
    throw ConfigError(out.str());
  }
}

std::string FilePath(const Node& parent, const std::string& key,
                     const std::filesystem::path& base) {
  if (!parent.Has(key)) FailAt(parent.Key(key), "missing (expected a file path)");
  const Node n = parent.Key(key);
  if (!n.node.IsScalar() || n.node.Scalar().empty()) Fail(n, "expected a file path");
  std::string text = n.node.Scalar();
  for (std::size_t at = text.find("${"); at != std::string::npos; at = text.find("${", at)) {
    const std::size_t end = text.find('}', at);
    if (end == std::string::npos) Fail(n, "expected ${NAME} to be closed by }");
    const std::string name = text.substr(at + 2, end - at - 2);
    const char* value = std::getenv(name.c_str());
    if (value == nullptr || *value == '\0') {
      Fail(n, "the environment variable " + name + " is not set (it names a folder of this path)");
    }
    text.replace(at, end - at + 1, value);
    at += std::string_view(value).size();
  }
  std::filesystem::path p(text);
  if (p.is_relative()) p = base / p;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(p, ec)) Fail(n, "no such file: " + p.string());
  return p.lexically_normal().string();
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open the file");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace rwbc::config::yaml
