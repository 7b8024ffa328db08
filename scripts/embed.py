#!/usr/bin/env python3
"""Writes a C file that embeds a file as a NUL-terminated byte array.

Usage: embed.py FILE SYMBOL > out.c   (defines SYMBOL[] and SYMBOL_len)."""
import sys

path, sym = sys.argv[1], sys.argv[2]
data = open(path, "rb").read()
out = [f"/* Generated from {path} by scripts/embed.py: do not edit. */",
       "#include <stddef.h>", f"const char {sym}[] = {{"]
for i in range(0, len(data), 16):
    out.append("    " + ", ".join(str(b) for b in data[i:i + 16]) + ",")
out.append("    0};")
out.append(f"const size_t {sym}_len = {len(data)};")
print("\n".join(out))
