#pragma once
// Simple closed meshes (mm) for tests, benchmarks and the built-in `fge render` scene.
// Triangles are counter-clockwise seen from outside (outward normals), as scene.h requires.

#include "fge/raycast_sensor/scene.h"

namespace fge::sensor {

// Axis-aligned box centred on the origin in x and y, standing on z = 0 (top at z = size_z).
TriangleMesh make_box(float size_x, float size_y, float size_z);

// Cylinder along z, axis through the origin, standing on z = 0; `segments` facets around.
TriangleMesh make_cylinder(float radius, float height, int segments = 48);

// A square floor at z = 0 facing +z, centred on the origin (two triangles).
TriangleMesh make_floor(float size);

}  // namespace fge::sensor
