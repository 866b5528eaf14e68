#!/usr/bin/env python3
"""The house rules on size: no file over 450 lines in sim/, app/, render/, python/, and no function
over 80 lines outside tests/ (a function: a line ending in ") {" at some indent, to the "}" at that
indent). Prints each breach; exit 1 when there is one. Usage: check_sizes.py [ROOT]."""
import re
import sys
from pathlib import Path

FILE_LIMIT, FUNC_LIMIT = 450, 80
ROOT = Path(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).resolve().parent.parent)
KEYWORDS = re.compile(r"^\s*(if|for|while|switch|else|do|try|catch|namespace|struct|class|enum|union|extern)\b|^\s*[}#/]|=\s*\[|\[[&=]?\]\s*\(")
HEAD = re.compile(r"\)\s*(const)?\s*(noexcept)?\s*(override)?\s*(->\s*[\w:<>&* ]+)?\s*(:\s*.*)?\{\s*$")


def functions(lines):
    """(name line, first, last) of each function definition, 1-based."""
    out = []
    i = 0
    while i < len(lines):
        line = lines[i]
        if HEAD.search(line) and not KEYWORDS.search(line):
            # the signature may start on an earlier line (wrapped parameters)
            indent = len(line) - len(line.lstrip())
            start = i
            while start > 0 and lines[start - 1].strip() and not lines[start - 1].rstrip().endswith((";", "{", "}")) \
                    and not lines[start - 1].lstrip().startswith(("//", "#")):
                start -= 1
            indent = len(lines[start]) - len(lines[start].lstrip())
            close = " " * indent + "}"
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
    bad = 0
    for top in ("sim", "app", "render", "python", "bench"):
        for f in sorted((ROOT / top).rglob("*")):
            if f.suffix not in (".cpp", ".hpp", ".h", ".py") or "fuzz" in f.parts:
                continue
            lines = f.read_text(errors="replace").splitlines()
            rel = f.relative_to(ROOT)
            if top != "bench" and len(lines) > FILE_LIMIT:
                print(f"{rel}: {len(lines)} lines (limit {FILE_LIMIT})")
                bad += 1
            if f.suffix == ".py":
                continue
            for name, a, b in functions(lines):
                if b - a + 1 > FUNC_LIMIT:
                    print(f"{rel}:{a}: function of {b - a + 1} lines (limit {FUNC_LIMIT}): {name}")
                    bad += 1
    print(f"{bad} over the limits")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
