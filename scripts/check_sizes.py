#!/usr/bin/env python3
"""The house rules (../shared/design/house.md), checked over the tree:
- no file over 450 lines in sim/, app/, render/, python/;
- the engine (sim/ outside sim/io/ and sim/copyleft/) includes no reader: no sim/io/ header, no
  JSON, no CLI, no child processes;
- no function over 80 lines outside tests/ (a function: a line ending in ") {" at some indent, to
  the "}" at that indent), and none taking 8 or more parameters (take a struct) — listed; with
  --functions a breach fails too.
Prints each breach; exit 1 when one fails. Usage: check_sizes.py [--functions] [ROOT]."""
import re
import sys
from pathlib import Path

FILE_LIMIT, FUNC_LIMIT, PARAM_LIMIT = 450, 80, 8
ARGS = [a for a in sys.argv[1:] if not a.startswith("--")]
STRICT_FUNCTIONS = "--functions" in sys.argv
ROOT = Path(ARGS[0] if ARGS else Path(__file__).resolve().parent.parent)
KEYWORDS = re.compile(r"^\s*(if|for|while|switch|else|do|try|catch|namespace|struct|class|enum|union|extern)\b"
                      r"|^\s*[}#/]|=\s*\[|\[[&=]?\]\s*\(")
HEAD = re.compile(r"\)\s*(const)?\s*(noexcept)?\s*(override)?\s*(->\s*[\w:<>&* ]+)?\s*(:\s*.*)?\{\s*$")
ENGINE_FORBIDDEN = re.compile(r'#include\s*[<"](sim/io/|nlohmann/|CLI/|sim/copyleft/|spawn\.h|sys/wait\.h)')


def parameters(signature):
    """The number of parameters of the first parenthesised list in a definition's signature."""
    sig = re.sub(r"^\s*template\s*<.*?>\s*", "", signature)
    sig = sig.replace("operator()", "operator")
    start = sig.find("(")
    if start < 0:
        return 0
    depth, commas, body = 0, 0, False
    for ch in sig[start:]:
        if ch in "(<[{":
            depth += 1
        elif ch in ")>]}":
            depth -= 1
            if depth == 0:
                break
        elif ch == "," and depth == 1:
            commas += 1
        elif depth == 1 and not ch.isspace():
            body = True
    return commas + 1 if body else 0


def functions(lines):
    """(signature, first line, last line, parameters) of each function definition, 1-based."""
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
                signature = " ".join(x.strip() for x in lines[start:i + 1])
                out.append((lines[start].strip()[:70], start + 1, j + 1, parameters(signature)))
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
            for name, a, b, n_params in functions(lines):
                if b - a + 1 > FUNC_LIMIT:
                    print(f"{rel}:{a}: function of {b - a + 1} lines (limit {FUNC_LIMIT}): {name}")
                    listed += 1
                if n_params >= PARAM_LIMIT:
                    print(f"{rel}:{a}: function of {n_params} parameters (take a struct from {PARAM_LIMIT}): {name}")
                    listed += 1
    print(f"{failed} file or layout breaches, {listed} functions over {FUNC_LIMIT} lines or of "
          f"{PARAM_LIMIT}+ parameters")
    return 1 if failed or (STRICT_FUNCTIONS and listed) else 0


if __name__ == "__main__":
    sys.exit(main())
