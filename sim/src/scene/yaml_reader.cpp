#include "scene/yaml_reader.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>

namespace lfsim::sim::yaml {
namespace {

using core::join;

// Rebuilds a node without source marks, so that errors on override values say
// "--set" instead of pointing at a line of the override's own text.
YAML::Node unmarked(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Scalar:
      return YAML::Node(n.Scalar());
    case YAML::NodeType::Sequence: {
      YAML::Node out(YAML::NodeType::Sequence);
      for (const auto& e : n) out.push_back(unmarked(e));
      return out;
    }
    case YAML::NodeType::Map: {
      YAML::Node out(YAML::NodeType::Map);
      for (const auto& kv : n) out[kv.first.Scalar()] = unmarked(kv.second);
      return out;
    }
    default:
      return YAML::Node(YAML::NodeType::Null);
  }
}

}  // namespace

Reader::Reader(YAML::Node node, std::shared_ptr<const std::string> file, std::string path)
    : node_(std::move(node)),
      file_(std::move(file)),
      path_(std::move(path)),
      used_(std::make_shared<std::set<std::string>>()) {
  if (node_ && !node_.IsNull() && !node_.IsMap()) {
    throw std::invalid_argument(where(node_) + ": " + (path_.empty() ? "<document>" : path_) +
                                ": expected a map of keys");
  }
  // yaml-cpp keeps both entries of a repeated key and lookups return the first, so the
  // second would be dropped without a word.
  if (node_ && node_.IsMap()) {
    std::map<std::string, YAML::Mark> seen;
    for (const auto& kv : node_) {
      const auto [it, fresh] = seen.emplace(kv.first.Scalar(), kv.first.Mark());
      if (!fresh) {
        const std::string first = it->second.is_null() ? "--set" : "line " + std::to_string(it->second.line + 1);
        throw std::invalid_argument(where(kv.first) + ": " + key_path(kv.first.Scalar()) +
                                    ": duplicate key (first given at " + first + ")");
      }
    }
  }
}

std::string Reader::key_path(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

std::string Reader::where(const YAML::Node& n) const {
  const YAML::Mark m = n.Mark();
  if (m.is_null()) return "--set";
  return *file_ + ":" + std::to_string(m.line + 1);
}

void Reader::fail(const std::string& key, const std::string& message) const {
  // A nested key ("exposure.gain", "schedule[2].t") points at its own node where it was
  // given, else at the deepest node above it that was. Nodes are handles and assigning
  // one writes through it, so the walk keeps a chain of copies instead.
  // A free map's keys may hold dots themselves (a campaign's `grid: {camera.width: ...}`).
  if (node_ && node_.IsMap() && key.find('.') != std::string::npos) {
    const YAML::Node& self = node_;
    if (self[key]) throw std::invalid_argument(where(self[key]) + ": " + key_path(key) + ": " + message);
  }
  std::vector<YAML::Node> chain{node_};
  std::string part;
  bool found = true;
  auto descend = [&] {
    if (!part.empty() && found) {
      const YAML::Node& c = chain.back();  // const lookups: a missing key must not be inserted
      const bool index = std::all_of(part.begin(), part.end(), [](unsigned char ch) { return std::isdigit(ch); });
      if (c && c.IsMap() && c[part]) chain.push_back(c[part]);
      else if (c && c.IsSequence() && index && std::stoul(part) < c.size()) chain.push_back(c[std::stoul(part)]);
      else found = false;
    }
    part.clear();
  };
  for (char ch : key) {
    if (ch == '.' || ch == '[' || ch == ']') descend();
    else part += ch;
  }
  descend();
  throw std::invalid_argument(where(chain.back()) + ": " + key_path(key) + ": " + message);
}

bool Reader::has(const std::string& key) const {
  return node_ && node_.IsMap() && node_[key] && !node_[key].IsNull();
}

YAML::Node Reader::value(const std::string& key) const {
  used_->insert(key);
  if (!node_ || !node_.IsMap()) return YAML::Node();
  return node_[key];
}

void Reader::finish() const {
  if (!node_ || !node_.IsMap()) return;
  for (const auto& kv : node_) {
    const std::string k = kv.first.Scalar();
    if (!used_->count(k)) {
      throw std::invalid_argument(where(kv.first.Mark().is_null() ? kv.second : kv.first) + ": " +
                                  key_path(k) + ": unknown key");
    }
  }
}

double Reader::get(const std::string& key, double fallback, Range range) const {
  YAML::Node n = value(key);
  if (!n || n.IsNull()) return fallback;
  double x = 0.0;
  if (!n.IsScalar() || !YAML::convert<double>::decode(n, x))
    fail(key, "expected a number, got '" + (n.IsScalar() ? n.Scalar() : std::string("a list or map")) + "'");
  if (!range.contains(x)) fail(key, "value " + n.Scalar() + " out of range (allowed " + range.describe() + ")");
  return x;
}

int Reader::get_int(const std::string& key, int fallback, Range range) const {
  YAML::Node n = value(key);
  if (!n || n.IsNull()) return fallback;
  int x = 0;
  if (!n.IsScalar() || !YAML::convert<int>::decode(n, x))
    fail(key, "expected an integer, got '" + (n.IsScalar() ? n.Scalar() : std::string("a list or map")) + "'");
  if (!range.contains(x)) fail(key, "value " + n.Scalar() + " out of range (allowed " + range.describe() + ")");
  return x;
}

std::uint64_t Reader::get_u64(const std::string& key, std::uint64_t fallback) const {
  YAML::Node n = value(key);
  if (!n || n.IsNull()) return fallback;
  std::uint64_t x = 0;
  if (!n.IsScalar() || n.Scalar().starts_with("-") || !YAML::convert<std::uint64_t>::decode(n, x))
    fail(key, "expected a non-negative integer, got '" +
                  (n.IsScalar() ? n.Scalar() : std::string("a list or map")) + "'");
  return x;
}

bool Reader::get_bool(const std::string& key, bool fallback) const {
  YAML::Node n = value(key);
  if (!n || n.IsNull()) return fallback;
  bool x = false;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, x))
    fail(key, "expected true or false, got '" + (n.IsScalar() ? n.Scalar() : std::string("a list or map")) + "'");
  return x;
}

std::string Reader::get_string(const std::string& key, const std::string& fallback) const {
  YAML::Node n = value(key);
  if (!n || n.IsNull()) return fallback;
  if (!n.IsScalar()) fail(key, "expected a string, got a list or map");
  return n.Scalar();
}

std::string Reader::get_enum(const std::string& key, const std::string& fallback,
                             const std::vector<std::string>& allowed) const {
  std::string s = get_string(key, fallback);
  for (const auto& a : allowed)
    if (a == s) return s;
  fail(key, "unknown value '" + s + "' (allowed: " + join(allowed) + ")");
}

std::vector<double> Reader::get_vector(const std::string& key, const std::vector<double>& fallback,
                                       Range range, std::size_t exact_size) const {
  YAML::Node n = value(key);
  if (!n || n.IsNull()) return fallback;
  if (!n.IsSequence()) fail(key, "expected a list of numbers");
  if (exact_size && n.size() != exact_size)
    fail(key, "expected " + std::to_string(exact_size) + " numbers, got " + std::to_string(n.size()));
  std::vector<double> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    double x = 0.0;
    if (!n[i].IsScalar() || !YAML::convert<double>::decode(n[i], x))
      fail(key, "element " + std::to_string(i) + " is not a number");
    if (!range.contains(x))
      fail(key, "element " + std::to_string(i) + " = " + n[i].Scalar() + " out of range (allowed " +
                    range.describe() + ")");
    out.push_back(x);
  }
  return out;
}

std::vector<std::string> Reader::get_string_list(const std::string& key, const std::vector<std::string>& fallback,
                                                 const std::vector<std::string>& allowed,
                                                 std::size_t min_size) const {
  YAML::Node n = value(key);
  if (!n || n.IsNull()) return fallback;
  if (!n.IsSequence()) fail(key, "expected a list of names (allowed: " + join(allowed) + ")");
  if (n.size() < min_size)
    fail(key, "expected at least " + std::to_string(min_size) + " name" + (min_size == 1 ? "" : "s") +
                  " (allowed: " + join(allowed) + ")");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    if (!n[i].IsScalar()) fail(key, "element " + std::to_string(i) + " is not a name");
    const std::string& s = n[i].Scalar();
    if (std::find(allowed.begin(), allowed.end(), s) == allowed.end())
      fail(key, "element " + std::to_string(i) + ": unknown value '" + s + "' (allowed: " + join(allowed) + ")");
    out.push_back(s);
  }
  return out;
}

std::vector<std::string> Reader::get_strings(const std::string& key, const std::vector<std::string>& fallback,
                                             std::size_t max_size) const {
  YAML::Node n = value(key);
  if (!n || n.IsNull()) return fallback;
  if (!n.IsSequence()) fail(key, "expected a list of strings");
  if (n.size() > max_size) fail(key, "more than " + std::to_string(max_size) + " elements");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    if (!n[i].IsScalar() || n[i].Scalar().empty())
      fail(key, "element " + std::to_string(i) + " is not a non-empty string");
    out.push_back(n[i].Scalar());
  }
  return out;
}

std::vector<std::array<double, 2>> Reader::get_pairs(const std::string& key) const {
  YAML::Node n = value(key);
  std::vector<std::array<double, 2>> out;
  if (!n || n.IsNull()) return out;
  if (!n.IsSequence()) fail(key, "expected a list of [x, y] pairs");
  for (std::size_t i = 0; i < n.size(); ++i) {
    const YAML::Node p = n[i];
    std::array<double, 2> xy{};
    if (!p.IsSequence() || p.size() != 2 || !YAML::convert<double>::decode(p[0], xy[0]) ||
        !YAML::convert<double>::decode(p[1], xy[1]) || !std::isfinite(xy[0]) || !std::isfinite(xy[1]))
      fail(key, "element " + std::to_string(i) + " is not an [x, y] pair of numbers");
    out.push_back(xy);
  }
  return out;
}

std::vector<std::string> Reader::keys() const {
  std::vector<std::string> out;
  if (!node_ || !node_.IsMap()) return out;
  for (const auto& kv : node_) {
    if (!kv.first.IsScalar()) throw std::invalid_argument(where(kv.first) + ": " + key_path("?") + ": a key must be a name");
    out.push_back(kv.first.Scalar());
    used_->insert(out.back());
  }
  return out;
}

namespace {

// A scalar as written, or a list of scalars in flow form; "" for anything else.
std::string value_text(const YAML::Node& n) {
  if (n.IsScalar()) return n.Scalar();
  if (!n.IsSequence()) return {};
  std::string out = "[";
  for (std::size_t i = 0; i < n.size(); ++i) {
    if (!n[i].IsScalar()) return {};
    out += (i ? ", " : "") + n[i].Scalar();
  }
  return out + "]";
}

}  // namespace

std::string Reader::get_value_text(const std::string& key) const {
  YAML::Node n = value(key);
  const std::string text = n ? value_text(n) : std::string();
  if (text.empty()) fail(key, "expected a value (a number, a name or a list of them)");
  return text;
}

std::vector<std::string> Reader::get_value_texts(const std::string& key, std::size_t max_size) const {
  YAML::Node n = value(key);
  if (!n || !n.IsSequence() || n.size() == 0) fail(key, "expected a list of values");
  if (n.size() > max_size) fail(key, "more than " + std::to_string(max_size) + " values");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string text = value_text(n[i]);
    if (text.empty()) fail(key, "element " + std::to_string(i) + " is not a value (a number, a name or a list of them)");
    out.push_back(text);
  }
  return out;
}

std::string Reader::where_is(const std::string& key) const {
  if (node_ && node_.IsMap() && node_[key]) return where(node_[key]);
  return where(node_);
}

Reader Reader::child(const std::string& key) const {
  YAML::Node n = value(key);
  if (n && !n.IsNull() && !n.IsMap()) fail(key, "expected a map of keys");
  return Reader(n ? n : YAML::Node(), file_, key_path(key));
}

std::vector<Reader> Reader::list(const std::string& key) const {
  YAML::Node n = value(key);
  std::vector<Reader> out;
  if (!n || n.IsNull()) return out;
  if (!n.IsSequence()) fail(key, "expected a list");
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string p = key_path(key) + "[" + std::to_string(i) + "]";
    if (!n[i].IsMap()) throw std::invalid_argument(where(n[i]) + ": " + p + ": expected a map of keys");
    out.emplace_back(n[i], file_, p);
  }
  return out;
}

void apply_override(YAML::Node& root, const std::string& path, const std::string& value) {
  // Split "a.b[2].c" (or "a.b.2.c") into a, b, 2, c: keys between dots, indices in
  // brackets, nothing empty.
  const auto bad_path = [&](std::size_t at, const std::string& what) -> void {
    throw std::invalid_argument("--set " + path + ": " + what + " at character " + std::to_string(at + 1) +
                                " of the key path (allowed key.key[index].key)");
  };
  if (path.empty()) throw std::invalid_argument("--set: empty key path (expected key.path=value)");
  std::vector<std::string> parts;
  std::vector<bool> bracketed;
  for (std::size_t i = 0; i < path.size();) {
    if (path[i] == '[') {
      const std::size_t close = path.find(']', i);
      if (close == std::string::npos) bad_path(i, "'[' without a closing ']'");
      const std::string index = path.substr(i + 1, close - i - 1);
      if (index.empty() || index.size() > 9 || index.find_first_not_of("0123456789") != std::string::npos)
        bad_path(i + 1, "list index '" + index + "' is not a non-negative integer");
      if (parts.empty()) bad_path(i, "an index needs a key before it");
      parts.push_back(index);
      bracketed.push_back(true);
      i = close + 1;
    } else {
      const std::size_t end = std::min(path.find_first_of(".[]", i), path.size());
      if (end < path.size() && path[end] == ']') bad_path(end, "']' without '['");
      if (end == i) bad_path(i, "empty key");  // only at the start: an empty one after '.' is caught there
      parts.push_back(path.substr(i, end - i));
      bracketed.push_back(false);
      i = end;
    }
    if (i < path.size() && path[i] == '.') {
      if (i + 1 == path.size()) bad_path(i, "empty key after the last '.'");
      if (path[i + 1] == '.' || path[i + 1] == '[' || path[i + 1] == ']') bad_path(i + 1, "empty key after '.'");
      ++i;
    } else if (i < path.size() && path[i] != '[') {
      bad_path(i, "expected '.' or '[' after ']'");
    }
  }
  const auto is_index = [&](std::size_t i) {
    return bracketed[i] || parts[i].find_first_not_of("0123456789") == std::string::npos;
  };
  // "world.obstacles" for parts[0 .. n).
  const auto prefix = [&](std::size_t n) {
    std::string p;
    for (std::size_t i = 0; i < n; ++i) {
      if (is_index(i)) p.append("[").append(parts[i]).append("]");
      else p.append(i ? "." : "").append(parts[i]);
    }
    return p;
  };

  // An empty value would parse as null, which reads as "key absent" and would quietly
  // restore the default.
  if (value.find_first_not_of(" \t") == std::string::npos)
    throw std::invalid_argument("--set " + path + ": empty value (write the value after '=')");

  YAML::Node parsed;
  try {
    parsed = unmarked(YAML::Load(value));
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument("--set " + path + ": cannot parse value '" + value + "': " + e.msg);
  }

  // yaml-cpp nodes are handles: assigning through `node` writes into `root`.
  std::vector<YAML::Node> chain{root};
  for (std::size_t i = 0; i < parts.size(); ++i) {
    YAML::Node node = chain.back();
    const std::string& k = parts[i];
    const bool last = i + 1 == parts.size();
    if (node.IsSequence()) {
      std::size_t idx = 0;
      try {
        std::size_t used = 0;
        idx = std::stoul(k, &used);
        if (used != k.size()) throw std::invalid_argument(k);
      } catch (const std::exception&) {
        throw std::invalid_argument("--set " + path + ": '" + k + "' is not a list index");
      }
      if (idx >= node.size())
        throw std::invalid_argument("--set " + path + ": index " + k + " out of range: " + prefix(i) + " has " +
                                    std::to_string(node.size()) + " entries");
      if (last) {
        // A list of numbers is one value to the reader, which reports it at the list's
        // line: replaced by an unmarked copy, its errors name --set instead of the file.
        const bool scalars = std::all_of(node.begin(), node.end(), [](const YAML::Node& e) { return e.IsScalar(); });
        if (scalars && i > 0) {
          YAML::Node copy = unmarked(node);
          copy[idx] = parsed;
          YAML::Node parent = chain[chain.size() - 2];
          if (parent.IsSequence())
            parent[std::stoul(parts[i - 1])] = copy;
          else
            parent[parts[i - 1]] = copy;
        } else {
          node[idx] = parsed;
        }
        return;
      }
      chain.push_back(node[idx]);
    } else {
      if (!node.IsMap() && !node.IsNull())
        throw std::invalid_argument("--set " + path + ": '" + k + "' is under a scalar value");
      if (last) {
        node[k] = parsed;
        return;
      }
      if (is_index(i + 1) && (!node[k] || node[k].IsNull()))
        throw std::invalid_argument("--set " + path + ": index " + parts[i + 1] + " out of range: " + prefix(i + 1) +
                                    " has 0 entries (the scene gives none)");
      if (!node[k]) node[k] = YAML::Node(YAML::NodeType::Map);
      chain.push_back(node[k]);
    }
  }
}

}  // namespace lfsim::sim::yaml
