#pragma once
// fge kernels: the count step behind one interface, the registry of kernels by name, the instruction-set dispatcher.
// One include for a user of the library; each header below says what it holds.

#include "fge/kernels/isa.h"
#include "fge/kernels/kernel.h"
#include "fge/kernels/registry.h"
