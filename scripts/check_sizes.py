#!/usr/bin/env python3
"""The house rules (../shared/design/house.md), checked over the tree:
- no file over 450 lines in sim/, app/, render/, python/;
- the engine (sim/ outside sim/io/ and sim/copyleft/) includes no reader: no sim/io/ header, no
  JSON, no CLI, no child processes;
- no function over 80 lines outside tests/ (a function: a line ending in ") {" at some indent, to
  the "}" at that indent) — listed; with --functions a breach fails too.
Prints each breach; exit 1 when one fails. Usage: check_sizes.py [--functions] [ROOT]."""
import re
import sys
from pathlib import Path

FILE_LIMIT, FUNC_LIMIT = 450, 80
ARGS = [a for a in sys.argv[1:] if not a.startswith("--")]
STRICT_FUNCTIONS = "--functions" in sys.argv
ROOT = Path(ARGS[0] if ARGS else Path(__file__).resolve().parent.parent)
KEYWORDS = re.compile(r"^\s*(if|for|while|switch|else|do|try|catch|namespace|struct|class|enum|union|extern)\b"
                      r"|^\s*[}#/]|=\s*\[|\[[&=]?\]\s*\(")
HEAD = re.compile(r"\)\s*(const)?\s*(noexcept)?\s*(override)?\s*(->\s*[\w:<>&* ]+)?\s*(:\s*.*)?\{\s*$")
ENGINE_FORBIDDEN = re.compile(r'#include\s*[<"](sim/io/|nlohmann/|CLI/|sim/copyleft/|spawn\.h|sys/wait\.h)')


def functions(lines):
    """(signature, first line, last line) of each function definition, 1-based."""
    out, i = [], 0
    while i < len(lines):
        line = lines[i]
        if HEAD.search(line) and not KEYWORDS.search(line):
            start = i  # the signature may start on an earlier line (wrapped parameters)
            while start > 0 and lines[start - 1].strip() and not lines[start - 1].rstrip().endswith((";", "{", "}")) \
                    and not lines[start - 1].lstrip().startswith(("//", "#")):
                start -= 1
            close = " " * (len(lines[start]) - len(lines[start].lstrip())) + "}"
            j = i + 1
            while j < len(lines) and not (lines[j].startswith(close) and
                                           (len(lines[j]) == len(close) or lines[j][len(close)] in " ;/)")):
                j += 1
            if j < len(lines):
                out.append((lines[start].strip()[:70], start + 1, j + 1))
                i = j
        i += 1
    return out


def main():
    failed = listed = 0
    for top in ("sim", "app", "render", "python"):
        for f in sorted((ROOT / top).rglob("*")):
            if f.suffix not in (".cpp", ".hpp", ".h", ".py"):
                continue
            lines = f.read_text(errors="replace").splitlines()
            rel = f.relative_to(ROOT)
            if len(lines) > FILE_LIMIT:
                print(f"{rel}: {len(lines)} lines (limit {FILE_LIMIT})")
                failed += 1
            if top == "sim" and rel.parts[1] not in ("io", "copyleft"):
                for n, line in enumerate(lines, 1):
                    if ENGINE_FORBIDDEN.search(line):
                        print(f"{rel}:{n}: the engine includes a reader: {line.strip()}")
                        failed += 1
            if f.suffix == ".py":
                continue
            for name, a, b in functions(lines):
                if b - a + 1 > FUNC_LIMIT:
                    print(f"{rel}:{a}: function of {b - a + 1} lines (limit {FUNC_LIMIT}): {name}")
                    listed += 1
    print(f"{failed} file or layout breaches, {listed} functions over {FUNC_LIMIT} lines")
    return 1 if failed or (STRICT_FUNCTIONS and listed) else 0


if __name__ == "__main__":
    sys.exit(main())
