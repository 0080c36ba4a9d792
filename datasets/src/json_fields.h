#pragma once
// Reading config structs from JSON with clear errors: every key must be known and of the right
// type, so a typo in a config file is an error, not a silently ignored setting.

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "fge/core/error.h"

namespace fge::datasets::detail {

struct JsonField {
  std::string key;
  std::function<void(const nlohmann::json& value, const std::string& where)> read;
};

inline JsonField number_field(std::string key, double* target) {
  return {std::move(key), [target](const nlohmann::json& v, const std::string& where) {
            if (!v.is_number()) throw Error(where, "must be a number");
            *target = v.get<double>();
          }};
}

inline JsonField integer_field(std::string key, int* target) {
  return {std::move(key), [target](const nlohmann::json& v, const std::string& where) {
            if (!v.is_number_integer()) throw Error(where, "must be an integer");
            const auto value = v.get<long long>();
            if (value < -2147483647ll || value > 2147483647ll) throw Error(where, "is out of range");
            *target = static_cast<int>(value);
          }};
}

inline JsonField string_field(std::string key, std::string* target) {
  return {std::move(key), [target](const nlohmann::json& v, const std::string& where) {
            if (!v.is_string()) throw Error(where, "must be a string");
            *target = v.get<std::string>();
          }};
}

inline void read_fields(const nlohmann::json& j, const std::string& source, const std::vector<JsonField>& fields) {
  if (!j.is_object()) throw Error(source, "must be a JSON object");
  for (const auto& [key, value] : j.items()) {
    const JsonField* field = nullptr;
    for (const auto& f : fields)
      if (f.key == key) field = &f;
    if (!field) {
      std::string known;
      for (const auto& f : fields) known += (known.empty() ? "" : ", ") + f.key;
      throw Error(source + "." + key, "unknown key (known: " + known + ")");
    }
    field->read(value, source + "." + key);
  }
}

}  // namespace fge::datasets::detail
