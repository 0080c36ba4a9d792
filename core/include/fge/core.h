#pragma once
// fge core: images, the one error type, camera intrinsics, depth codecs, strict JSON, output files, the PNG writer, randomness, the parallel loop, the median.
// One include for a user of the library; each header below says what it holds.

#include "fge/core/camera.h"
#include "fge/core/depth_codec.h"
#include "fge/core/error.h"
#include "fge/core/files.h"
#include "fge/core/image.h"
#include "fge/core/json.h"
#include "fge/core/parallel.h"
#include "fge/core/png.h"
#include "fge/core/random.h"
#include "fge/core/stats.h"
