#pragma once
// The picture of a result, in the spirit of the paper's Fig. 11: the height map shaded, the
// poses found graspable tinted sky blue, the best grasp drawn as the gripper's outline with a
// blue circle, the other ranked grasps marked with their rank.

#include <string>

#include "fge/pipeline/pipeline.h"

namespace fge::pipeline {

// Writes a colour PNG; throws fge::Error naming `path` when it cannot be written.
void write_overlay(const PipelineResult& result, const std::string& path);

}  // namespace fge::pipeline
