// Loading roleswap-check's configuration file: JSON (the report's "config" object) or TOML (the same
// fields, e.g. `variant = "hardened"`, `[pinned]` with `0 = 0`, `[timeouts]`). A TOML file is turned
// into the JSON object spec_from_json reads, so both formats share one set of field checks.
#pragma once

#include <toml++/toml.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace roleswap::model {

namespace detail {

inline std::string toml_where(const toml::source_region& s) {
  return "line " + std::to_string(s.begin.line) + ", column " + std::to_string(s.begin.column);
}

inline nlohmann::json toml_to_json(const toml::node& n, const std::string& key) {
  if (const auto* t = n.as_table()) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& [k, v] : *t) out[std::string(k.str())] = toml_to_json(v, std::string(k.str()));
    return out;
  }
  if (const auto* a = n.as_array()) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& v : *a) out.push_back(toml_to_json(v, key));
    return out;
  }
  if (const auto* v = n.as_integer()) return v->get();
  if (const auto* v = n.as_boolean()) return v->get();
  if (const auto* v = n.as_string()) return v->get();
  // Every field of a configuration is an integer, a boolean, a string or a list/table of them.
  throw std::invalid_argument("'" + key + "' at " + toml_where(n.source()) +
                              ": floating-point and date values are not configuration values");
}

inline bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

}  // namespace detail

/// The configuration in `path` as the JSON object spec_from_json reads; TOML when the name ends in
/// `.toml`, JSON otherwise. Throws std::invalid_argument with the file name and position on bad input.
inline nlohmann::json load_config_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot open '" + path + "'");
  if (detail::ends_with(path, ".toml")) {
    std::stringstream text;
    text << in.rdbuf();
    try {
      const toml::table table = toml::parse(text.str(), path);
      return detail::toml_to_json(table, "");
    } catch (const toml::parse_error& e) {
      throw std::invalid_argument("'" + path + "' is not valid TOML (" + detail::toml_where(e.source()) +
                                  "): " + std::string(e.description()));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("'" + path + "': " + e.what());
    }
  }
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::invalid_argument("'" + path + "' is not valid JSON: " + e.what());
  }
}

}  // namespace roleswap::model
