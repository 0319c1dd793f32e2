#!/usr/bin/env python3
"""Checks the crate's layering: every `crate::<module>` import points to a module of the same
or a lower layer, and the top-level modules have no import cycle. Run from the repository
root; exits 1 and names the offending imports otherwise."""
import os, re, sys

# Lowest first; modules on one line form one layer (they may not import each other in a cycle).
LAYERS = [
    ["error", "fingerprint"],
    ["cluster"],
    ["solver"],
    ["specimen"],
    ["scene"],
    ["lab"],
    ["ensemble", "study", "calibrate"],
    ["design"],
    ["report"],
    ["output"],
    ["cli"],
]
rank = {m: k for k, layer in enumerate(LAYERS) for m in layer}
edges, bad = set(), []
for root, _, files in os.walk("src"):
    for f in files:
        if not f.endswith(".rs"):
            continue
        path = os.path.join(root, f)
        parts = os.path.relpath(path, "src").split(os.sep)
        top = parts[0][:-3] if len(parts) == 1 else parts[0]
        if top not in rank:
            continue
        text = open(path).read()
        text = text.split("#[cfg(test)]")[0]  # test modules may reach anywhere
        text = "\n".join(l for l in text.splitlines() if not l.lstrip().startswith("//"))
        for m in set(re.findall(r"crate::([a-z_]+)", text)):
            if m not in rank or m == top:
                continue
            edges.add((top, m))
            if rank[m] > rank[top]:
                bad.append(f"{path}: {top} imports {m}, a higher layer")
# Cycles among modules of one layer.
for a, b in edges:
    if (b, a) in edges and a < b:
        bad.append(f"import cycle: {a} <-> {b}")
# Cycles between sibling files of one module, where imports name the sibling
# (`super::name::…` or `crate::top::name::…`).
sib = set()
for root, _, files in os.walk("src"):
    for f in files:
        if not f.endswith(".rs") or f == "mod.rs":
            continue
        path = os.path.join(root, f)
        rel = os.path.relpath(path, "src").split(os.sep)
        if len(rel) != 2:
            continue
        top, me = rel[0], rel[1][:-3]
        text = open(path).read().split("#[cfg(test)]")[0]
        text = "\n".join(l for l in text.splitlines() if not l.lstrip().startswith("//"))
        names = set(re.findall(r"super::([a-z_]+)::", text))
        names |= set(re.findall(r"crate::" + top + r"::([a-z_]+)::", text))
        names |= set(re.findall(r"super::([a-z_]+)\b(?!::)", text)) & {
            g[:-3] for g in os.listdir(root) if g.endswith(".rs")
        }
        for n in names:
            if n != me and os.path.exists(os.path.join(root, n + ".rs")):
                sib.add((f"{top}::{me}", f"{top}::{n}"))
for a, b in sib:
    if (b, a) in sib and a < b:
        bad.append(f"import cycle: {a} <-> {b}")
for b in sorted(bad):
    print(b)
sys.exit(1 if bad else 0)
