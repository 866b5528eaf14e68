#!/usr/bin/env bash
# Runs every ```sh block of the README's "How-tos" section, as written and in order, in a fresh
# folder that holds the repository's scenes/ and build/python (the module), with the built
# softcontact first on PATH. A block
# that fails fails the test, naming the block's first line.
# A tree built without the Python module (the sanitizer tree: SOFTCONTACT_PYTHON=OFF) leaves out
# the blocks that import it, and says which.
# Usage: readme_examples.sh README.md BIN_DIR SCENES_DIR [python|no-python]
set -euo pipefail
readme=$1 bin=$(cd "$2" && pwd) scenes=$(cd "$3" && pwd) python=${4:-python}
work=$(mktemp -d)
[ -n "${KEEP:-}" ] && echo "keeping $work" || trap 'rm -rf "$work"' EXIT
ln -s "$scenes" "$work/scenes"
mkdir "$work/build" && ln -s "$bin/../python" "$work/build/python"
export PATH="$bin:$PATH"
# The how-to blocks, one file each.
awk -v dir="$work" '
  /^## / { in_howto = ($0 == "## How-tos") }
  in_howto && /^```sh$/ { n++; file = sprintf("%s/block_%02d.sh", dir, n); inblock = 1; next }
  inblock && /^```$/ { inblock = 0; close(file); next }
  inblock { print > file }
' "$readme"
blocks=("$work"/block_*.sh)
[ -e "${blocks[0]}" ] || { echo "no sh blocks in the How-tos of $readme"; exit 1; }
cd "$work"
passed=0 without=0
for b in "${blocks[@]}"; do
  first=$(grep -v '^\s*$' "$b" | head -n 1)
  if [ "$python" = no-python ] && grep -q 'build/python' "$b"; then
    echo "README example not run (this build has no Python module): $first"
    without=$((without + 1))
    continue
  fi
  if bash -euo pipefail "$b" > "$b.out" 2>&1; then
    passed=$((passed + 1))
  else
    echo "README example failed: $first"
    cat "$b.out"
    exit 1
  fi
done
if [ "$without" -gt 0 ]; then
  echo "README: ${passed} how-to blocks ran, ${without} left out (no Python module)"
else
  echo "README: ${passed} how-to blocks ran"
fi
