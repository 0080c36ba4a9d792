// The `fast` kernel's inner loops for the scalar instruction set (flags set per file in CMake).
#define FGE_FAST_ISA isa_scalar
#define FGE_FAST_ISA_NAME "scalar"
#include "fast_isa_impl.h"

namespace fge::kernels::detail {
const FastRoutines& fast_routines_scalar() { return isa_scalar::routines(); }
}  // namespace fge::kernels::detail
