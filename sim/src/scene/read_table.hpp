// Reads a scene section through its table (lfsim/core/config_table.hpp): every field
// with the strict yaml::Reader (type, range, allowed names: errors at FILE:LINE), every
// section and list recursively, then the table's cross-field rules, reported at the
// line of the key they blame. Keys a table cannot hold (a pose written in degrees, a
// file to load, whether a key was given at all) are read by an overload of
// read_beyond_table(const yaml::Reader&, T&) beside the struct's parser, found by
// argument-dependent lookup; the default reads nothing.
#pragma once

#include "lfsim/core/config_table.hpp"
#include "scene/yaml_reader.hpp"

#include <type_traits>

namespace lfsim::sim::scene_parse {

template <class T>
void read_beyond_table(const yaml::Reader&, T&) {}

template <class C, class T>
void read_field(const yaml::Reader& r, const core::Field<C, T>& f, T& v) {
  const std::string key(f.key);
  if constexpr (std::is_same_v<T, double>) {
    v = r.get(key, v, f.range);
  } else if constexpr (std::is_same_v<T, int>) {
    v = r.get_int(key, v, f.range);
  } else if constexpr (std::is_same_v<T, bool>) {
    v = r.get_bool(key, v);
  } else if constexpr (std::is_same_v<T, std::string>) {
    v = f.names.empty() ? r.get_string(key, v) : r.get_enum(key, v, f.names);
  } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
    v = r.get_string_list(key, v, f.names, f.min_names);
  } else {
    using E = typename T::value_type;
    const std::vector<double> x = r.get_vector(key, {v.begin(), v.end()}, f.range, v.size());
    for (std::size_t i = 0; i < v.size(); ++i) {
      if constexpr (std::is_same_v<E, int>) {
        if (x[i] != static_cast<double>(static_cast<int>(x[i])))
          r.fail(key, "element " + std::to_string(i) + " = " + format_double(x[i]) + " is not an integer");
      }
      v[i] = static_cast<E>(x[i]);
    }
  }
}

template <class Tab>
void read_table(const yaml::Reader& r, const Tab& t, typename Tab::Config& out);

// The keys of `t` itself and of its base tables; sections and list items are read whole.
template <class Tab, class C>
void read_fields(const yaml::Reader& r, const Tab& t, C& out) {
  t.for_each([&](const auto& e) {
    using E = std::decay_t<decltype(e)>;
    if constexpr (core::is_base<E>::value) {
      read_fields(r, *e.table, out);
    } else if constexpr (core::is_section<E>::value) {
      read_table(r.child(std::string(e.key)), *e.table, out.*e.member);
    } else if constexpr (core::is_list<E>::value) {
      const std::string key(e.key);
      auto& items = out.*e.member;
      if (r.has(key)) items.clear();
      for (const yaml::Reader& item : r.list(key)) {
        items.emplace_back();
        read_table(item, *e.table, items.back());
      }
    } else {
      read_field(r, e, out.*e.member);
      // Every limit the reader does not know (an ordered pair) is the table's.
      try {
        core::check_field(e, out.*e.member);
      } catch (const core::ConfigError& err) {
        r.fail(err.key(), err.message());
      }
    }
  });
}

// The cross-field rules of `t` and of its base tables.
template <class Tab, class C>
void check_rules(const yaml::Reader& r, const Tab& t, const C& c) {
  t.for_each([&](const auto& e) {
    if constexpr (core::is_base<std::decay_t<decltype(e)>>::value) check_rules(r, *e.table, c);
  });
  if (!t.rules) return;
  try {
    t.rules(c);
  } catch (const core::ConfigError& err) {
    r.fail(err.key(), err.message());
  }
}

// Reads every key of `t` into `out` (keys absent keep out's value) and the keys beyond
// it, rejects unknown keys (before the rules: a misspelt key is the better message),
// then checks the rules.
template <class Tab>
void read_table(const yaml::Reader& r, const Tab& t, typename Tab::Config& out) {
  read_fields(r, t, out);
  read_beyond_table(r, out);
  r.finish();
  check_rules(r, t, out);
}

}  // namespace lfsim::sim::scene_parse
