#!/usr/bin/env bash
# Fails, listing them, when any C++ source of the repository is not as clang-format 14 (Debian 12's)
# and .clang-format would write it. Fix with: git ls-files '*.cpp' '*.hpp' | xargs clang-format -i
set -euo pipefail
cd "$(dirname "$0")/.."
format=$(command -v clang-format-14 || command -v clang-format)
mapfile -t files < <(git ls-files '*.cpp' '*.hpp' 2> /dev/null || find components tools tests -name '*.[ch]pp')
bad=()
for f in "${files[@]}"; do
  "$format" --dry-run --Werror "$f" > /dev/null 2>&1 || bad+=("$f")
done
if ((${#bad[@]})); then
  echo "crest: ${#bad[@]} file(s) not formatted with $("$format" --version | head -1):" >&2
  printf '  %s\n' "${bad[@]}" >&2
  echo "fix: git ls-files '*.cpp' '*.hpp' | xargs $format -i" >&2
  exit 1
fi
echo "crest: ${#files[@]} C++ files formatted"
