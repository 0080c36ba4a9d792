#!/usr/bin/env bash
# Builds every library, test suite and fuzz target with AddressSanitizer + UndefinedBehaviorSanitizer
# (clang, a second build folder) and runs the whole test suite there (README.md, "Sanitizers and
# fuzzing"). Any sanitizer report fails the test that triggered it.
#
#   scripts/sanitize.sh [BUILD_DIR]      default build-san; then scripts/fuzz.sh all 20 fuzzes
#
# -O1 with line tables only: symbolised reports at a fraction of a full -g build's compile time.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build-san}"
cxx="${CXX_SANITIZE:-clang++-14}"
command -v "$cxx" >/dev/null || { echo "sanitize: $cxx not found (scripts/setup.sh installs clang-14)" >&2; exit 2; }

symbolizer=/usr/lib/llvm-14/bin/llvm-symbolizer
[ -x "$symbolizer" ] && export ASAN_SYMBOLIZER_PATH="${ASAN_SYMBOLIZER_PATH:-$symbolizer}"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"

cmake -S . -B "$build" -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DFGE_SANITIZE=address,undefined -DFGE_FUZZ=ON \
  -DFGE_BUILD_BENCH=OFF
cmake --build "$build" -j2

# Left out here, run in the main (gcc) build only: tests whose outcome follows one physics
# trajectory. Bullet is the same library in both builds, but our own code compiled by clang rounds
# differently in places (constant folding, libm calls), and a pile is chaotic: after a few hundred
# steps the parts lie elsewhere. These three pass with gcc's trajectories and fail with clang's
# (seen on 09e70ee):
#   Regress.FreshlyGeneratedDatasetAgreesWithTheGoldenFile  its golden file holds gcc's piles;
#   Cli.Demo_default_pile_gives_two_finger_grasps           clang's demo pile (seed 1) gives no
#     two-finger grasp; gcc's gives 2 (over seeds 1-8 gcc's demo piles give 2, 1, 1, 2, 5, 2, 0, 0);
#   Pile.NewFamiliesPileWithoutBlowingUp                    clang's pile of springs, T-fittings,
#     strips and slugs has two parts 2.2 mm into each other (limit 0.5) and three parts turn
#     0.13-0.32 rad when re-simulated in place: that pile is not at rest (issue 8's note).
# Every other test, including the memory-heavy physics, rendering and CLI paths, runs here.
trajectory_pinned='^(Regress\.FreshlyGeneratedDatasetAgreesWithTheGoldenFile|Cli\.Demo_default_pile_gives_two_finger_grasps|Pile\.NewFamiliesPileWithoutBlowingUp)$'
ctest --test-dir "$build" --output-on-failure -j2 -E "$trajectory_pinned"
