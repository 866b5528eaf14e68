"""Prints a study.csv without its wall-time columns (ms_*, pareto, steps_over_deadline,
keeps_realtime), the part two runs of one plan must agree on. Usage: study_stable.py study.csv"""
import csv
import sys

rows = list(csv.reader(open(sys.argv[1], newline="")))
keep = [i for i, h in enumerate(rows[0])
        if not h.startswith("ms_") and h not in ("pareto", "steps_over_deadline", "keeps_realtime")]
for r in rows:
    print(",".join(r[i] for i in keep))
