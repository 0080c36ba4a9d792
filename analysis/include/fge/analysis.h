#pragma once
// fge analysis: kernel comparison, the judge and its metrics, bin-clearing trials and their planners,
// reports, regression runs.
// One include for a user of the library; each header below says what it holds.

#include "fge/analysis/compare_kernels.h"
#include "fge/analysis/judge.h"
#include "fge/analysis/judge_metrics.h"
#include "fge/analysis/regress.h"
#include "fge/analysis/report.h"
#include "fge/analysis/segmentation_quality.h"
#include "fge/analysis/trials.h"
#include "fge/analysis/trials_planners.h"
