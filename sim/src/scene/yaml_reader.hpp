// A strict reader over a yaml-cpp map node for scene parsing.
//
// Every value read is checked for type and range, every key of the map must be read
// by the section parser (finish() reports the first one that was not, i.e. an
// unknown key), and every error names "FILE:LINE: key.path: problem". Values that
// came from a --set override have no line; their errors read "--set key.path: ...".
#pragma once

#include "lfsim/core/config_table.hpp"

#include <yaml-cpp/yaml.h>

#include <array>
#include <limits>
#include <memory>
#include <set>
#include <string>
#include <vector>

namespace lfsim::sim::yaml {

// Limits come from the section tables (lfsim/core/config_table.hpp).
using Range = core::Range;

class Reader {
 public:
  // `node` must be a map (or null, read as an empty map). `file` names the source.
  Reader(YAML::Node node, std::shared_ptr<const std::string> file, std::string path);

  bool has(const std::string& key) const;

  double get(const std::string& key, double fallback, Range range = {}) const;
  int get_int(const std::string& key, int fallback, Range range = {}) const;
  std::uint64_t get_u64(const std::string& key, std::uint64_t fallback) const;
  bool get_bool(const std::string& key, bool fallback) const;
  std::string get_string(const std::string& key, const std::string& fallback) const;
  // A string that must be one of `allowed`.
  std::string get_enum(const std::string& key, const std::string& fallback,
                       const std::vector<std::string>& allowed) const;
  template <std::size_t N>
  std::array<double, N> get_array(const std::string& key, const std::array<double, N>& fallback,
                                  Range range = {}) const {
    std::vector<double> v = get_vector(key, {fallback.begin(), fallback.end()}, range, N);
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) out[i] = v[i];
    return out;
  }
  // A list of numbers; `exact_size` 0 = any length.
  std::vector<double> get_vector(const std::string& key, const std::vector<double>& fallback,
                                 Range range = {}, std::size_t exact_size = 0) const;
  // A list of strings, each one of `allowed`, at least `min_size` of them.
  std::vector<std::string> get_string_list(const std::string& key, const std::vector<std::string>& fallback,
                                           const std::vector<std::string>& allowed,
                                           std::size_t min_size = 1) const;
  // A list of [a, b] pairs (e.g. polyline points).
  // A list of non-empty strings of any value (file paths); at most max_size of them.
  std::vector<std::string> get_strings(const std::string& key, const std::vector<std::string>& fallback,
                                       std::size_t max_size) const;
  std::vector<std::array<double, 2>> get_pairs(const std::string& key) const;

  // The keys of this map in file order, each marked read: a map whose keys are free
  // (a campaign's `--set` grid), read one by one with the getters above.
  std::vector<std::string> keys() const;
  // A value as the text of a `--set` value: a scalar as written, a list of scalars in flow
  // form ("[1, 2]"); a map or nested list is refused.
  std::string get_value_text(const std::string& key) const;
  // A list of such values (each a scalar or a flow list of scalars), 1 .. max_size of them.
  std::vector<std::string> get_value_texts(const std::string& key, std::size_t max_size) const;
  // "FILE:LINE" of `key`'s value, of this map when the key is absent ("--set" for an override).
  std::string where_is(const std::string& key) const;

  // A nested map; a missing key gives an empty reader (all defaults).
  Reader child(const std::string& key) const;
  // A list of maps; a missing key gives an empty list.
  std::vector<Reader> list(const std::string& key) const;

  // Throws std::invalid_argument "FILE:LINE: path.key: message".
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;
  // Throws for the first key of this map that no getter consumed.
  void finish() const;

  const std::string& path() const { return path_; }
  const std::string& file() const { return *file_; }

 private:
  YAML::Node value(const std::string& key) const;  // marks key as used
  std::string key_path(const std::string& key) const;
  std::string where(const YAML::Node& n) const;

  YAML::Node node_;
  std::shared_ptr<const std::string> file_;
  std::string path_;
  std::shared_ptr<std::set<std::string>> used_;
};

// Applies one --set override to a parsed document: walks `path` (a.b[2].c or
// a.b.2.c), creating maps where keys are missing, and sets the leaf to the YAML
// scalar or flow value `value`. Throws std::invalid_argument on a malformed path or
// an index past the end of a list.
void apply_override(YAML::Node& root, const std::string& path, const std::string& value);

}  // namespace lfsim::sim::yaml
