#pragma once
// The one way files of configuration and data are read from JSON: strict keys and strict types.
// A misspelt key, a wrong type, a fractional count or a non-finite number is an fge::Error that
// names the file and the key, e.g.  "cfg.json: graspability.orientations: must be a whole number".
//
//   json::ObjectReader r(j, "cfg.json", "graspability");
//   r.read("orientations", config.orientations);     // optional: absent keeps the default
//   r.require("kernel", config.kernel);              // required: absent is an error
//   r.choice("mode", config.mode, {{"a", Mode::a}, {"b", Mode::b}});
//   if (const auto* sub = r.find("nested")) { ... json::ObjectReader(*sub, r.source(), r.path("nested")) ... }
//   r.finish();                                      // every key not asked for is an error
//
// "comment" is allowed in every object and ignored.

#include <cstdint>
#include <initializer_list>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "fge/core/error.h"

namespace fge::json {

using Json = nlohmann::json;

// Parses a file; throws fge::Error naming `path` when it is missing, unreadable or malformed.
Json read_file(const std::string& path);
// Parses text; `source` names it in errors.
Json parse(std::string_view text, const std::string& source);
// Serialises with a 2-space indent and a final newline (the form every output file uses); bytes
// of a string that are not UTF-8 are written as U+FFFD.
std::string dump(const Json& j);
// Writes dump(j) to `path` (replacing it); throws fge::Error naming `path` when it cannot be
// written completely (missing folder, full disk, no permission).
void write_file(const std::string& path, const Json& j);

// The error input for `path` inside `source`: "source: path" (or either alone when the other is empty).
std::string describe(const std::string& source, const std::string& path);
// `parent.key`, or `key` at the top level.
std::string join_path(const std::string& parent, std::string_view key);

// Typed conversions of one value; `source` and `path` name it in errors.
double to_number(const Json& v, const std::string& source, const std::string& path);  // finite
std::int64_t to_integer(const Json& v, const std::string& source, const std::string& path);  // whole
int to_int(const Json& v, const std::string& source, const std::string& path);  // whole, int range
std::uint64_t to_unsigned(const Json& v, const std::string& source, const std::string& path);
bool to_bool(const Json& v, const std::string& source, const std::string& path);
std::string to_string(const Json& v, const std::string& source, const std::string& path);
// An array of finite numbers; `size` (if non-zero) is the required length.
std::vector<double> to_numbers(const Json& v, const std::string& source, const std::string& path,
                               std::size_t size = 0);

// Reads the keys of one JSON object, refusing keys nobody asked for (at finish()).
class ObjectReader {
 public:
  // Throws fge::Error when `j` is not an object. `source` names the file (or "config", "--flag");
  // `path` is the object's key path inside it ("" for the top level). `j` must outlive the reader.
  ObjectReader(const Json& j, std::string source, std::string path = "");

  // Optional keys: when absent, `out` keeps its value. Numbers must be finite; integers whole
  // (8.0 is 8, 8.7 is an error) and in the target's range.
  ObjectReader& read(std::string_view key, double& out);
  ObjectReader& read(std::string_view key, float& out);
  ObjectReader& read(std::string_view key, int& out);
  ObjectReader& read(std::string_view key, std::int64_t& out);
  ObjectReader& read(std::string_view key, std::uint64_t& out);
  ObjectReader& read(std::string_view key, bool& out);
  ObjectReader& read(std::string_view key, std::string& out);

  // Required keys: absent is an error naming the key.
  template <class T>
  ObjectReader& require(std::string_view key, T& out) {
    if (!has(key)) throw Error(describe(source_, path_), "missing key \"" + std::string(key) + "\"");
    return read(key, out);
  }

  // A string naming one of `names`; anything else is an error listing the choices.
  template <class Enum>
  ObjectReader& choice(std::string_view key, Enum& out,
                       std::initializer_list<std::pair<std::string_view, Enum>> names) {
    return choice_in(key, out, names.begin(), names.size());
  }
  // The same with a table kept for writing too (choice_name): constexpr std::pair<std::string_view,
  // Enum> kModes[] = {{"a", Mode::a}, ...};  r.choice("mode", mode, kModes);
  template <class Enum, std::size_t N>
  ObjectReader& choice(std::string_view key, Enum& out, const std::pair<std::string_view, Enum> (&names)[N]) {
    return choice_in(key, out, names, N);
  }

  // Raw access (nested objects, arrays): marks the key known; nullptr when absent.
  const Json* find(std::string_view key);
  // The same for a required key.
  const Json& at(std::string_view key);
  bool has(std::string_view key) const { return j_.contains(key); }

  const std::string& source() const { return source_; }
  // The key path of `key` in this object, for nested readers and messages.
  std::string path(std::string_view key) const { return join_path(path_, key); }
  // The error input for `key`: "source: path.key".
  std::string where(std::string_view key) const { return describe(source_, path(key)); }

  // Throws fge::Error for the first key that no read/require/choice/find asked for, listing the
  // known ones. Call it once every key has been read.
  void finish() const;

 private:
  template <class Enum>
  ObjectReader& choice_in(std::string_view key, Enum& out, const std::pair<std::string_view, Enum>* names,
                          std::size_t count) {
    const Json* v = find(key);
    if (!v) return *this;
    if (v->is_string()) {
      const std::string& s = v->get_ref<const std::string&>();
      for (std::size_t i = 0; i < count; ++i)
        if (names[i].first == s) {
          out = names[i].second;
          return *this;
        }
    }
    std::string list;
    for (std::size_t i = 0; i < count; ++i) list += (list.empty() ? "" : ", ") + std::string(names[i].first);
    throw Error(describe(source_, path(key)), "must be one of: " + list);
  }

  const Json& j_;  // must outlive the reader
  std::string source_;
  std::string path_;
  std::set<std::string, std::less<>> known_;
};

// The name of `value` in a choice table (what ObjectReader::choice reads back); "" if absent.
template <class Enum, std::size_t N>
std::string_view choice_name(Enum value, const std::pair<std::string_view, Enum> (&names)[N]) {
  for (const auto& [name, v] : names)
    if (v == value) return name;
  return "";
}

// A value that may be absent, as JSON: the value, or null.
template <class T>
nlohmann::json or_null(const std::optional<T>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

}  // namespace fge::json
