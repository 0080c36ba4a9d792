#pragma once
// The pipeline library in one include: the method on a depth map (GraspPlanner, run_pipeline and
// their configuration), its stages, gripper descriptions and types (with each shipped type's
// builder), depth files, the frame's noise and the container found in it, poses, overlays, the recorded maps and synthetic scenes.

#include "fge/pipeline/depth_io.h"
#include "fge/pipeline/graspability.h"
#include "fge/pipeline/graspability_stages.h"
#include "fge/pipeline/gripper.h"
#include "fge/pipeline/gripper_shape.h"
#include "fge/pipeline/gripper_type.h"
#include "fge/pipeline/grippers/mask_pair.h"
#include "fge/pipeline/grippers/three_finger.h"
#include "fge/pipeline/grippers/two_finger.h"
#include "fge/pipeline/grippers/vacuum.h"
#include "fge/pipeline/height_map.h"
#include "fge/pipeline/maps.h"
#include "fge/pipeline/noise.h"
#include "fge/pipeline/overlay.h"
#include "fge/pipeline/pipeline.h"
#include "fge/pipeline/pose.h"
#include "fge/pipeline/segmentation.h"
#include "fge/pipeline/specks.h"
#include "fge/pipeline/synthetic_scene.h"
#include "fge/pipeline/workspace.h"
