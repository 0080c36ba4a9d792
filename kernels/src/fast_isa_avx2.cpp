// The `fast` kernel's inner loops for the avx2 instruction set (flags set per file in CMake).
#define FGE_FAST_ISA isa_avx2
#define FGE_FAST_ISA_NAME "avx2"
#include "fast_isa_impl.h"

namespace fge::kernels::detail {
const FastRoutines& fast_routines_avx2() { return isa_avx2::routines(); }
}  // namespace fge::kernels::detail
