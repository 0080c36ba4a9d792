#include "fge/datasets/config.h"

#include <fstream>

#include <nlohmann/json.hpp>

#include "fge/core/error.h"
#include "json_fields.h"

namespace fge::datasets {

void DatasetConfig::validate(const std::string& source) const {
  if (split.empty() || split.find('/') != std::string::npos || split == "." || split == ".." || split == "models")
    throw Error(source + ".split", "must be a plain folder name other than \"models\", got \"" + split + "\"");
  pile.validate(source + ".pile");
  sensor.validate(source + ".sensor");
}

nlohmann::json to_json(const DatasetConfig& config) {
  sensor::SensorConfig recorded = config.sensor;
  recorded.threads = 0;  // never part of the result, so never part of the record
  return {{"seed", config.seed}, {"split", config.split}, {"pile", to_json(config.pile)}, {"sensor", sensor::to_json(recorded)}};
}

DatasetConfig dataset_config_from_json(const nlohmann::json& j, const std::string& source) {
  using namespace detail;
  DatasetConfig config;
  read_fields(j, source,
              {{"seed",
                [&](const nlohmann::json& v, const std::string& where) {
                  if (!v.is_number_unsigned()) throw Error(where, "must be a non-negative integer");
                  config.seed = v.get<std::uint64_t>();
                }},
               string_field("split", &config.split),
               {"pile", [&](const nlohmann::json& v, const std::string& where) { config.pile = pile_from_json(v, where); }},
               {"sensor", [&](const nlohmann::json& v, const std::string& where) {
                  config.sensor = sensor::sensor_config_from_json(v, where);
                }}});
  config.validate(source);
  return config;
}

DatasetConfig load_dataset_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path, "cannot open config file");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw Error(path, std::string("malformed JSON: ") + e.what());
  }
  return dataset_config_from_json(j, path);
}

}  // namespace fge::datasets
