#!/usr/bin/env bash
# Configures, builds (-j2) and runs the tests.
#   scripts/build-and-test.sh [BUILD_DIR [CTEST_ARGS...]]
# BUILD_DIR defaults to `build`. Extra configure arguments come from the
# environment variable FIXLAG_CMAKE_ARGS (e.g. "-DFIXLAG_WERROR=ON"), the
# build type from FIXLAG_BUILD_TYPE (default Release).
#
# Assertions stay on in every build type: the per-type flags are set without
# -DNDEBUG (Release: -O2, RelWithDebInfo: -O1 -g), because a test run that
# compiles the asserts away checks less. (Passing -UNDEBUG in CMAKE_CXX_FLAGS
# would not work: CMake puts the per-type -DNDEBUG after it.)
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${1:-build}
if [ $# -gt 0 ]; then shift; fi
read -r -a extra <<< "${FIXLAG_CMAKE_ARGS:-}"
cmake -S . -B "$build_dir" \
  -DCMAKE_BUILD_TYPE="${FIXLAG_BUILD_TYPE:-Release}" \
  -DCMAKE_CXX_FLAGS_RELEASE=-O2 \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g" \
  "${extra[@]}"
cmake --build "$build_dir" -j2
ctest --test-dir "$build_dir" --output-on-failure -j2 "$@"
