#!/usr/bin/env python3
"""Print the HIDDEN table of src/world/limits.rs: the ranges of every Default_Ignorable_Code_Point,
Bidi_Control and general category Cf, Zl or Zp character, merged.

Reads the Unicode Character Database files (Debian's unicode-data package puts them in
/usr/share/unicode; give another folder as the first argument).
"""
import sys

UCD = sys.argv[1] if len(sys.argv) > 1 else "/usr/share/unicode"


def ranges(file, prop):
    """The code point ranges that `file` lists with property `prop`."""
    out = []
    for line in open(f"{UCD}/{file}", encoding="utf-8"):
        line = line.split("#")[0].strip()
        if not line:
            continue
        cp, p = [x.strip() for x in line.split(";")[:2]]
        if p == prop:
            a, _, b = cp.partition("..")
            out.append((int(a, 16), int(b or a, 16)))
    return out


def categories(cats):
    """The code points of the general categories `cats` (UnicodeData.txt), one range each."""
    out = []
    for line in open(f"{UCD}/UnicodeData.txt", encoding="utf-8"):
        f = line.split(";")
        if f[2] in cats:
            out.append((int(f[0], 16), int(f[0], 16)))
    return out


every = sorted(
    ranges("DerivedCoreProperties.txt", "Default_Ignorable_Code_Point")
    + ranges("PropList.txt", "Bidi_Control")
    + categories({"Cf", "Zl", "Zp"})
)
merged = []
for a, b in every:
    if merged and a <= merged[-1][1] + 1:
        merged[-1] = (merged[-1][0], max(b, merged[-1][1]))
    else:
        merged.append((a, b))
print(f"const HIDDEN: [(u32, u32); {len(merged)}] = [")
for a, b in merged:
    print(f"    (0x{a:X}, 0x{b:X}),")
print("];")
