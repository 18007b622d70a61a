#!/usr/bin/env python3
"""Writes fuzz seeds into fuzz/seeds/<target>/ from the bad-input corpus (tests/bad/*.toml)
and the test data (tests/data, tests/scenes). Run by run.sh."""
import hashlib, pathlib, shutil, tomllib

here = pathlib.Path(__file__).resolve().parent
root = here.parent
out = here / "seeds"
shutil.rmtree(out, ignore_errors=True)
seeds = {"iea21_reader": [], "bsdf_xml": [], "mkillum_options": []}

for case in sorted((root / "tests/bad").glob("*.toml")):
    c = tomllib.loads(case.read_text())
    files = {k: v.encode() for k, v in c.get("files", {}).items()}
    files.update({k: bytes.fromhex("".join(v.split())) for k, v in c.get("files_hex", {}).items()})
    cmd, args = c["cmd"], c.get("args", [])
    for name, data in files.items():
        if name.endswith(".xml"):
            seeds["bsdf_xml"].append(data)
        elif name.endswith(".rad"):
            seeds["mkillum_options"].append(data)
        elif cmd == "btdf2radiance" or args[:1] == ["convert"]:
            seeds["iea21_reader"].append(data)
        elif args[:1] == ["check"]:
            seeds["bsdf_xml"].append(data)
    if cmd == "mkillum":
        seeds["mkillum_options"].append(c.get("stdin", "").encode())
        seeds["mkillum_options"].append("\0".join(args).encode())

for p in (root / "tests/data/iea21").glob("*"):
    seeds["iea21_reader"].append(p.read_bytes())
for p in (root / "tests/data/bsdf").glob("*.xml"):
    seeds["bsdf_xml"].append(p.read_bytes())
for p in (root / "tests/scenes/mkillum").rglob("*"):
    if p.is_file() and (p.suffix == ".rad" or p.name == "args"):
        seeds["mkillum_options"].append(p.read_bytes())

for target, items in seeds.items():
    d = out / target
    d.mkdir(parents=True)
    for data in items:
        (d / hashlib.sha1(data).hexdigest()).write_bytes(data)
    print(f"{target}: {len(list(d.iterdir()))} seeds")
