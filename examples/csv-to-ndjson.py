#!/usr/bin/env python3
"""A CSV of quarter cars to potholed request documents, one a line.

Usage: csv-to-ndjson.py [FLEET.csv] > requests.ndjson

The CSV has a header row with the columns name, sprung_mass [kg],
unsprung_mass [kg], suspension_stiffness [N/m], tire_stiffness [N/m] and
speed [m/s]; every data row becomes the request document of line N (row N
after the header), all over the same irregularity (IRREGULARITY below).
A value that is not a number is passed on as text, so that potholed
refuses that line alone and the lines stay aligned with the rows.
Feed the output to `potholed compute --ndjson`.
"""
import csv
import json
import sys

# The cosine pothole of the paper's section 4: 1 cm deep, 1.2 m long.
IRREGULARITY = {"shape": "cosine", "depth": 0.01, "width": 1.2}
VEHICLE = ("sprung_mass", "unsprung_mass", "suspension_stiffness",
           "tire_stiffness")


def number(text):
    try:
        return float(text)
    except ValueError:
        return text


def main():
    src = open(sys.argv[1], newline="") if len(sys.argv) > 1 else sys.stdin
    out = sys.stdout
    for row in csv.DictReader(src):
        vehicle = {"model": "quarter_car"}
        vehicle.update((k, number(row[k])) for k in VEHICLE)
        doc = {"vehicle": vehicle, "irregularity": IRREGULARITY,
               "speed": number(row["speed"])}
        out.write(json.dumps(doc, separators=(",", ":")) + "\n")


if __name__ == "__main__":
    main()
