#!/usr/bin/env python3
"""Lists the Rust functions longer than N lines (default 80) under a folder (default src),
longest first: `python3 tools/long_functions.py [DIR] [N]`. Counts by brace depth over each
`fn` body (strings and line comments removed first), so it is a guide, not a parser."""
import re, sys, os
N = int(sys.argv[2]) if len(sys.argv) > 2 else 80
root = sys.argv[1] if len(sys.argv) > 1 else "src"
fn_re = re.compile(r'^\s*(pub(\([^)]*\))?\s+)?(const\s+)?(async\s+)?(unsafe\s+)?(extern\s+"[^"]*"\s+)?fn\s+(\w+)')
def strip(line):
    # drop strings, chars and line comments crudely
    line = re.sub(r'"(\\.|[^"\\])*"', '""', line)
    line = re.sub(r"'(\\.|[^'\\])'", "''", line)
    i = line.find('//')
    return line if i < 0 else line[:i]
out = []
for dp, _, fs in os.walk(root):
    for f in fs:
        if not f.endswith('.rs'): continue
        p = os.path.join(dp, f)
        lines = open(p, encoding='utf-8', errors='replace').read().split('\n')
        i = 0
        in_raw = False
        while i < len(lines):
            m = fn_re.match(lines[i])
            if m:
                name = m.group(7); start = i; depth = 0; opened = False; j = i
                while j < len(lines):
                    s = strip(lines[j])
                    if not opened and ';' in s and '{' not in s:
                        break  # declaration without body
                    for ch in s:
                        if ch == '{': depth += 1; opened = True
                        elif ch == '}': depth -= 1
                    if opened and depth <= 0: break
                    j += 1
                n = j - start + 1
                if opened and n > N: out.append((n, p, start + 1, name))
                i += 1  # nested fns counted too
            else:
                i += 1
for n, p, l, name in sorted(out, reverse=True):
    print(f"{n:5d} {p}:{l} {name}")
print(f"{len(out)} functions over {N} lines", file=sys.stderr)
