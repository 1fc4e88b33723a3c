#!/usr/bin/env bash
# Fails when any C++ file of the project is not clang-format clean (.clang-format at the root).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
files=$(find include src tests tools examples -name '*.hpp' -o -name '*.cpp' | sort)
clang-format --dry-run --Werror $files
echo "clang-format: $(echo "$files" | wc -w) files clean"
