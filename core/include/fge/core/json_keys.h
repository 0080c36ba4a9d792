#pragma once
// Configuration files are data a person types: a misspelt key must be an error, never a
// silently ignored setting.

#include <algorithm>
#include <initializer_list>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "fge/core/error.h"

namespace fge {

// Throws fge::Error naming `source` when `j` is not an object or holds a key outside `known`
// ("comment" is always allowed).
inline void require_known_keys(const nlohmann::json& j, std::initializer_list<std::string_view> known,
                               const std::string& source, const std::string& section) {
  if (!j.is_object()) throw Error(source, section + " must be a JSON object");
  for (const auto& item : j.items()) {
    const std::string& key = item.key();
    if (key == "comment" || std::find(known.begin(), known.end(), key) != known.end()) continue;
    std::string list;
    for (std::string_view k : known) list += (list.empty() ? "" : ", ") + std::string(k);
    throw Error(source, section + ": unknown key \"" + key + "\" (known: " + list + ")");
  }
}

}  // namespace fge
