#pragma once
// STL (ASCII or binary) to an indexed TriangleMesh. Coordinates are taken as millimetres,
// multiplied by `scale`. Exactly equal vertex positions are merged.

#include <string>

#include "fge/raycast_sensor/scene.h"

namespace fge::sensor {

// Throws fge::Error naming `path` for a missing, truncated, empty or non-finite file.
TriangleMesh load_stl(const std::string& path, float scale = 1.0f);

}  // namespace fge::sensor
