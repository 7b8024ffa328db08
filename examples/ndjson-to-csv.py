#!/usr/bin/env python3
"""potholed's answers, one a line, to a CSV of results, a row a contact.

Usage: potholed compute --ndjson requests.ndjson |
       ndjson-to-csv.py FLEET.csv > results.csv

FLEET.csv is the CSV csv-to-ndjson.py read: answer "line": N is the
vehicle of its row N after the header (so the answers may come in any
order, or from several --shard runs concatenated).  Each result gives a
row per contact: name, speed [m/s], contact (from 1), peak_bound [N] (the
bound on the dynamic tyre load) and rms [N]; a refused line gives one row
with its problem's detail in the last column.
"""
import csv
import json
import sys


def main():
    with open(sys.argv[1], newline="") as f:
        names = [row["name"] for row in csv.DictReader(f)]
    out = csv.writer(sys.stdout, lineterminator="\n")
    out.writerow(["name", "speed", "contact", "peak_bound", "rms", "problem"])
    for text in sys.stdin:
        answer = json.loads(text)
        name = names[answer["line"] - 1]
        if "peak_bound" not in answer:
            out.writerow([name, "", "", "", "", answer.get("detail", "")])
            continue
        for c, (peak, rms) in enumerate(
                zip(answer["peak_bound"], answer["rms"]), start=1):
            out.writerow([name, repr(answer["speed"]), c, repr(peak),
                          repr(rms), ""])


if __name__ == "__main__":
    main()
