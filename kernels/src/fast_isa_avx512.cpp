// The `fast` kernel's inner loops for the avx512 instruction set (flags set per file in CMake).
#define FGE_FAST_ISA isa_avx512
#define FGE_FAST_ISA_NAME "avx512"
#include "fast_isa_impl.h"

namespace fge::kernels::detail {
const FastRoutines& fast_routines_avx512() { return isa_avx512::routines(); }
}  // namespace fge::kernels::detail
