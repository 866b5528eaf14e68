#!/usr/bin/env python3
"""docs/performance.md, as `make bench` writes it: every table parses (each row as many cells as
its header, the measured cells numbers) and every benchmark the binary registers is named in a
table. Usage: test_perf_doc.py DOC BENCH_BINARY. Exit 0 on success, 1 with the reasons."""
import re
import subprocess
import sys

doc, binary = sys.argv[1:3]
lines = open(doc, encoding="utf-8").read().splitlines()
errors, named = [], set()
i = 0
tables = 0
while i < len(lines):
    if lines[i].startswith("|") and i + 1 < len(lines) and re.match(r"^\|(-+\|)+$", lines[i + 1].replace(":", "")):
        tables += 1
        header = [c.strip() for c in lines[i].strip("|").split("|")]
        i += 2
        while i < len(lines) and lines[i].startswith("|"):
            cells = [c.strip() for c in lines[i].strip("|").split("|")]
            if len(cells) != len(header):
                errors.append(f"{doc}:{i + 1}: {len(cells)} cells under a header of {len(header)}")
            m = re.fullmatch(r"`([^`]+)`", cells[0])
            if m:
                named.add(m.group(1))
                for h, c in zip(header[1:], cells[1:]):
                    if c and not re.fullmatch(r"[-+]?[0-9.]+(e[-+]?[0-9]+)?( (ns|us|ms|s))?", c):
                        errors.append(f"{doc}:{i + 1}: column '{h}': expected a number, found '{c}'")
            i += 1
    else:
        i += 1
listed = subprocess.run([binary, "--benchmark_list_tests"], capture_output=True, text=True, check=True).stdout.split()
missing = [b for b in listed if b not in named]
if tables == 0:
    errors.append(f"{doc}: no tables")
if missing:
    errors.append(f"{doc}: {len(missing)} benchmarks named in no table, e.g. {missing[:3]}")
for e in errors:
    print(e)
print(f"{tables} tables, {len(named)} benchmarks named, {len(listed)} registered")
sys.exit(1 if errors else 0)
