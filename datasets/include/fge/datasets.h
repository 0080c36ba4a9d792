#pragma once
// fge datasets: parts, bins, physics piles, dataset configuration, generation, the BOP-layout writer and reader.
// One include for a user of the library; each header below says what it holds.

#include "fge/datasets/bin.h"
#include "fge/datasets/bop.h"
#include "fge/datasets/config.h"
#include "fge/datasets/dataset.h"
#include "fge/datasets/generate.h"
#include "fge/datasets/parts.h"
#include "fge/datasets/physics.h"
#include "fge/datasets/pile.h"
#include "fge/datasets/sha256.h"
