#pragma once
// fge raycast_sensor: scenes of placed meshes, the structured-light sensor, STL and built-in meshes.
// One include for a user of the library; each header below says what it holds.

#include "fge/raycast_sensor/primitives.h"
#include "fge/raycast_sensor/scene.h"
#include "fge/raycast_sensor/sensor.h"
#include "fge/raycast_sensor/stl.h"
