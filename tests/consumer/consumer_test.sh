#!/usr/bin/env bash
# Installs the build tree into a scratch prefix, then configures, builds and runs tests/consumer (a
# project of its own) against it with find_package(flexarm): the package is usable from outside.
# Usage: consumer_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$(cd "$1" && pwd) src=$(cd "$2" && pwd)
scratch=$(mktemp -d "${TMPDIR:-/tmp}/flexarm-consumer.XXXXXX")
trap 'rm -rf "$scratch"' EXIT
cmake --install "$build" --prefix "$scratch/prefix" > "$scratch/install.log"
cmake -S "$src/tests/consumer" -B "$scratch/build" -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_PREFIX_PATH="$scratch/prefix" > "$scratch/configure.log" || { cat "$scratch/configure.log"; exit 1; }
cmake --build "$scratch/build" -j2 > "$scratch/build.log" || { cat "$scratch/build.log"; exit 1; }
# nothing of the source or build tree may be referenced by the installed package
if grep -rlF -e "$src/include" -e "$build" "$scratch"/prefix/lib*/cmake/flexarm >/dev/null 2>&1; then
  echo "the installed package refers to the source or build tree:"; grep -rnF -e "$src/include" -e "$build" "$scratch"/prefix/lib*/cmake/flexarm; exit 1
fi
"$scratch/build/consumer" "$src/problems/paper.yaml"
# The installed Python package imports from the prefix's dist-packages (Debian's python3), with nothing
# of the build tree on the path.
if [ -d "$scratch"/prefix/lib/python3*/dist-packages/flexarm ]; then
  (cd "$scratch" && PYTHONPATH=$(echo "$scratch"/prefix/lib/python3*/dist-packages) /usr/bin/python3 -c \
    "import flexarm, sys; assert flexarm.__file__.startswith('$scratch'), flexarm.__file__; \
     print('python', flexarm.__version__, flexarm.riccati([[0.0]], [[1.0]], [[1.0]], [[1.0]]).status)")
fi
