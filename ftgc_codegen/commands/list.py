"""ftgc-gen list: models, their loops and scenarios."""

from __future__ import annotations

import argparse
import json

HELP = "list models, their loops (states, inputs, weights), declared interface and scenarios"


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("model", nargs="?", help="only this model")
    p.add_argument("--json", action="store_true", help="print one JSON document")


def model_entry(name: str) -> dict:
    """One model as list prints it: from generated/<name>/manifest.json when that is up to date with models/ and
    templates/ (no CasADi, no model code run), else from the model itself."""
    from ..build import generated_dir
    from ..errors import FtgcError
    from ..manifest import input_hash, read_manifest

    try:
        doc = read_manifest(generated_dir(name))
        lay = doc["layout"]
        if "listing" in lay and doc.get("source_hash") == input_hash(name):
            return {"name": name, **lay["listing"], "interface": lay["interface"]}
    except (FtgcError, KeyError, OSError, ValueError):
        pass
    from ..codegen import listing
    from ..registry import load_model

    m = load_model(name)
    # through JSON with sorted keys, as the manifest holds it: both routes print the same document
    return json.loads(json.dumps({"name": m.name, **listing(m), "interface": m.interface.to_dict()}, sort_keys=True))


def run(args: argparse.Namespace) -> int:
    from ..errors import FtgcError
    from ..registry import model_names
    from ..scenario_index import names

    known = model_names()
    if args.model and args.model not in known:
        raise FtgcError(f"unknown model '{args.model}'; known models: {', '.join(known) or '(none)'}")
    doc = {"models": [model_entry(n) for n in ([args.model] if args.model else known)],
           "scenarios": names()}
    if args.json:
        print(json.dumps(doc, indent=2))
        return 0
    for m in doc["models"]:
        print(f"{m['name']}: {m['description']}")
        for lp in m["loops"]:
            print(f"  loop {lp['name']}: states {lp['states']} -> inputs {lp['inputs']}"
                  f"{'; params ' + str(lp['params']) if lp['params'] else ''}"
                  f"{'; tracks ' + str(lp['tracked']) if lp['tracked'] else ''}"
                  f"{'; z' if lp['bias_state_z'] else ''}; factorisations {lp['factorisations']} "
                  f"(default {lp['default']})")
        itf = m["interface"]
        if itf["inputs"] or itf["plant_states"]:
            req = sum(1 for s in itf["inputs"] if s["required"])
            print(f"  interface: {len(itf['inputs'])} controller inputs ({req} required), {len(itf['outputs'])} "
                  f"outputs, {len(itf['telemetry'])} telemetry items; units and meanings in "
                  f"docs/interfaces/{m['name']}.md (--json prints them)")
    if doc["scenarios"]:
        print("scenarios: " + ", ".join(doc["scenarios"]))
    return 0
