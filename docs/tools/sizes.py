#!/usr/bin/env python3
"""List the Rust source files over a line limit and the functions over a length limit.

Usage: python3 docs/tools/sizes.py [--files N] [--fns N] [--skip PREFIX ...] [ROOT]

ROOT defaults to src/. A function's length counts from its `fn` line to its closing brace
(doc comments and attributes not counted); braces inside strings, chars and comments are
ignored. Exits 0 always: it reports, the reader decides.
"""
import argparse
import os
import re

FN = re.compile(r"^\s*(pub(\([^)]*\))?\s+)?((const|async|unsafe|extern\s+\"C\")\s+)*fn\s+(\w+)")


def code_only(line, state):
    """The line without string/char literals and comments; `state` carries a block comment."""
    out = []
    i = 0
    while i < len(line):
        if state["block"]:
            end = line.find("*/", i)
            if end < 0:
                return "".join(out)
            state["block"] = False
            i = end + 2
        elif line.startswith("//", i):
            break
        elif line.startswith("/*", i):
            state["block"] = True
            i += 2
        elif line[i] == '"':
            i += 1
            while i < len(line) and line[i] != '"':
                i += 2 if line[i] == "\\" else 1
            i += 1
        elif line[i] == "'" and re.match(r"'(\\.[^']*|[^\\'])'", line[i:]):
            i += re.match(r"'(\\.[^']*|[^\\'])'", line[i:]).end()
        else:
            out.append(line[i])
            i += 1
    return "".join(out)


def functions(lines):
    """(name, first line, length) of every fn with a body."""
    found = []
    state = {"block": False}
    stack = []  # (name, start line, depth at which its body opened)
    depth = 0
    pending = None
    for n, raw in enumerate(lines, 1):
        code = code_only(raw, state)
        m = FN.match(code)
        if m:
            pending = (m.group(5), n)
        for ch in code:
            if ch == "{":
                depth += 1
                if pending:
                    stack.append((pending[0], pending[1], depth))
                    pending = None
            elif ch == "}":
                if stack and stack[-1][2] == depth:
                    name, start, _ = stack.pop()
                    found.append((name, start, n - start + 1))
                depth -= 1
            elif ch == ";" and pending and not stack or (ch == ";" and pending and stack and stack[-1][2] != depth):
                pending = None  # a declaration without a body (trait method)
    return found


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("root", nargs="?", default="src")
    ap.add_argument("--files", type=int, default=600)
    ap.add_argument("--fns", type=int, default=80)
    ap.add_argument("--skip", nargs="*", default=[])
    args = ap.parse_args()
    big_files, long_fns = [], []
    for d, _, fs in sorted(os.walk(args.root)):
        for f in sorted(fs):
            if not f.endswith(".rs"):
                continue
            path = os.path.join(d, f)
            if any(path.startswith(s) for s in args.skip):
                continue
            with open(path, encoding="utf-8") as fh:
                lines = fh.read().split("\n")
            if lines and lines[-1] == "":
                lines.pop()
            if len(lines) > args.files:
                big_files.append((len(lines), path))
            for name, start, length in functions(lines):
                if length > args.fns:
                    long_fns.append((length, f"{path}:{start}", name))
    print(f"files over {args.files} lines: {len(big_files)}")
    for n, p in sorted(big_files, reverse=True):
        print(f"  {n:5}  {p}")
    print(f"functions over {args.fns} lines: {len(long_fns)}")
    for n, at, name in sorted(long_fns, reverse=True):
        print(f"  {n:5}  {at}  {name}")


if __name__ == "__main__":
    main()
