/// \file config_io.h
/// \brief Strict JSON configuration: one declaration of each parameter serves reading, writing
/// (`vasc run --print-config`) and validation. Unknown keys, wrong types and out-of-range values
/// are errors that name the key ("smooth.iterations: expected an integer in [0, 10000], got -3").
///
/// JSON is parsed with nlohmann-json (Debian nlohmann-json3-dev: header-only, well kept, exact
/// error positions). A parameter set is described once by a function template
///     template <class V> void describe(V& v, My_parameters& p) { v("iterations", p.iterations, 0, 10000); ... }
/// that is called with a Config_reader or a Config_writer.
#pragma once

#include <cgal_vasc/core/exceptions.h>

#include <nlohmann/json.hpp>

#include <array>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

namespace cgal_vasc::pipeline {

/// \brief Reads values from a JSON object; remembers which keys were used so that `finish()`
/// can refuse unknown ones.
class Config_reader {
public:
  Config_reader(const nlohmann::json& object, std::string path) : m_json(object), m_path(std::move(path)) {
    if (!m_json.is_object())
      throw Invalid_input(where() + "expected an object, got " + std::string(m_json.type_name()));
  }

  /// \brief A number in [lo, hi].
  template <class T, std::enable_if_t<std::is_arithmetic_v<T> && !std::is_same_v<T, bool>, int> = 0>
  void operator()(const char* key, T& value, T lo = std::numeric_limits<T>::lowest(),
                  T hi = std::numeric_limits<T>::max()) {
    const nlohmann::json* j = find(key);
    if (!j)
      return;
    if constexpr (std::is_integral_v<T>) {
      if (!j->is_number_integer())
        throw Invalid_input(name(key) + ": expected an integer, got " + j->dump());
      const long long v = j->get<long long>();
      if (v < static_cast<long long>(lo) || v > static_cast<long long>(hi))
        throw Invalid_input(name(key) + ": " + std::to_string(v) + " is out of range [" + std::to_string(lo) +
                            ", " + std::to_string(hi) + "]");
      value = static_cast<T>(v);
    } else {
      if (!j->is_number())
        throw Invalid_input(name(key) + ": expected a number, got " + j->dump());
      const double v = j->get<double>();
      if (!(v >= lo && v <= hi))
        throw Invalid_input(name(key) + ": " + j->dump() + " is out of range [" + num(lo) + ", " + num(hi) + "]");
      value = static_cast<T>(v);
    }
  }
  void operator()(const char* key, bool& value) {
    if (const nlohmann::json* j = find(key)) {
      if (!j->is_boolean())
        throw Invalid_input(name(key) + ": expected true or false, got " + j->dump());
      value = j->get<bool>();
    }
  }
  void operator()(const char* key, std::string& value) {
    if (const nlohmann::json* j = find(key)) {
      if (!j->is_string())
        throw Invalid_input(name(key) + ": expected a string, got " + j->dump());
      value = j->get<std::string>();
    }
  }
  /// \brief A string from a fixed set of choices.
  void choice(const char* key, std::string& value, const std::vector<std::string>& choices) {
    std::string v = value;
    (*this)(key, v);
    bool ok = false;
    std::string list;
    for (const auto& c : choices) {
      ok = ok || c == v;
      list += (list.empty() ? "" : ", ") + c;
    }
    if (!ok)
      throw Invalid_input(name(key) + ": '" + v + "' is not one of " + list);
    value = v;
  }
  /// \brief Three numbers [x, y, z].
  void operator()(const char* key, std::array<double, 3>& value) {
    if (const nlohmann::json* j = find(key))
      value = triplet(*j, name(key));
  }
  /// \brief A list of triplets [[x, y, z], ...].
  void operator()(const char* key, std::vector<std::array<double, 3>>& value) {
    if (const nlohmann::json* j = find(key)) {
      if (!j->is_array())
        throw Invalid_input(name(key) + ": expected a list of [x, y, z], got " + j->dump());
      value.clear();
      for (std::size_t i = 0; i < j->size(); ++i)
        value.push_back(triplet((*j)[i], name(key) + "[" + std::to_string(i) + "]"));
    }
  }
  /// \brief Two numbers [low, high] with low < high.
  void operator()(const char* key, std::array<double, 2>& value) {
    if (const nlohmann::json* j = find(key))
      value = pair(*j, name(key));
  }
  /// \brief An optional interval: null or absent leaves it empty.
  void operator()(const char* key, std::optional<std::array<double, 2>>& value) {
    if (const nlohmann::json* j = find(key)) {
      if (j->is_null())
        value.reset();
      else
        value = pair(*j, name(key));
    }
  }
  /// \brief An optional number in [lo, hi]: null or absent leaves it empty.
  void operator()(const char* key, std::optional<double>& value, double lo, double hi) {
    if (const nlohmann::json* j = find(key)) {
      if (j->is_null()) {
        value.reset();
        return;
      }
      double v = 0;
      (*this)(key, v, lo, hi);
      value = v;
    }
  }
  /// \brief An optional triplet: null or absent leaves it empty.
  void operator()(const char* key, std::optional<std::array<double, 3>>& value) {
    if (const nlohmann::json* j = find(key)) {
      if (j->is_null())
        value.reset();
      else
        value = triplet(*j, name(key));
    }
  }
  /// \brief A nested object described by `describe(reader, value)`.
  template <class F>
  void section(const char* key, F&& describe) {
    const nlohmann::json* j = find(key);
    if (!j)
      return;
    Config_reader sub(*j, name(key));
    describe(sub);
    sub.finish();
  }
  /// \brief Refuses keys that no description used.
  void finish() const {
    for (auto it = m_json.begin(); it != m_json.end(); ++it)
      if (!m_used.count(it.key()))
        throw Invalid_input("config: unknown key '" + name(it.key().c_str()) + "'");
  }
  const std::string& path() const { return m_path; }
  /// \brief The raw value of `key` (marked as used), or null when absent: for lists of objects
  /// that a caller reads with nested readers.
  const nlohmann::json* raw(const char* key) { return find(key); }
  /// \brief "section.key" as errors name it.
  std::string name(const char* key) const { return m_path.empty() ? std::string(key) : m_path + "." + key; }

private:
  const nlohmann::json* find(const char* key) {
    m_used.insert(key);
    auto it = m_json.find(key);
    return it == m_json.end() ? nullptr : &*it;
  }
  std::string where() const { return m_path.empty() ? "config: " : m_path + ": "; }
  static std::string num(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  }
  static std::array<double, 2> pair(const nlohmann::json& j, const std::string& what) {
    if (!j.is_array() || j.size() != 2 || !j[0].is_number() || !j[1].is_number())
      throw Invalid_input(what + ": expected [low, high], got " + j.dump());
    const std::array<double, 2> v{j[0].get<double>(), j[1].get<double>()};
    if (!(v[0] < v[1]))
      throw Invalid_input(what + ": low must be below high, got " + j.dump());
    return v;
  }
  static std::array<double, 3> triplet(const nlohmann::json& j, const std::string& what) {
    if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
      throw Invalid_input(what + ": expected [x, y, z], got " + j.dump());
    return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
  }

  const nlohmann::json& m_json;
  std::string m_path;
  std::set<std::string> m_used;
};

/// \brief Writes every described value (defaults included) into a JSON object.
class Config_writer {
public:
  explicit Config_writer(nlohmann::json& object) : m_json(object) {}
  template <class T, std::enable_if_t<std::is_arithmetic_v<T> && !std::is_same_v<T, bool>, int> = 0>
  void operator()(const char* key, T& value, T = T{}, T = T{}) {
    m_json[key] = value;
  }
  void operator()(const char* key, bool& value) { m_json[key] = value; }
  void operator()(const char* key, std::string& value) { m_json[key] = value; }
  void choice(const char* key, std::string& value, const std::vector<std::string>&) { m_json[key] = value; }
  void operator()(const char* key, std::array<double, 3>& value) { m_json[key] = value; }
  void operator()(const char* key, std::vector<std::array<double, 3>>& value) {
    m_json[key] = nlohmann::json::array();
    for (const auto& v : value)
      m_json[key].push_back(v);
  }
  void operator()(const char* key, std::optional<std::array<double, 3>>& value) {
    m_json[key] = value ? nlohmann::json(*value) : nlohmann::json();
  }
  void operator()(const char* key, std::array<double, 2>& value) { m_json[key] = value; }
  void operator()(const char* key, std::optional<std::array<double, 2>>& value) {
    m_json[key] = value ? nlohmann::json(*value) : nlohmann::json();
  }
  void operator()(const char* key, std::optional<double>& value, double = 0, double = 0) {
    m_json[key] = value ? nlohmann::json(*value) : nlohmann::json();
  }
  template <class F>
  void section(const char* key, F&& describe) {
    nlohmann::json sub = nlohmann::json::object();
    Config_writer w(sub);
    describe(w);
    m_json[key] = sub;
  }
  void finish() const {}
  /// \brief Sets `key` to a value built by the caller.
  void raw(const char* key, nlohmann::json value) { m_json[key] = std::move(value); }

private:
  nlohmann::json& m_json;
};

} // namespace cgal_vasc::pipeline
