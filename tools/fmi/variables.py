#!/usr/bin/env python3
"""Prints the variables of an FMU's model description as a Markdown table (docs/FMI.md).

    python3 tools/fmi/variables.py target/fmu/dp_plant.fmu
"""

import sys

from fmpy import read_model_description


def main():
    md = read_model_description(sys.argv[1])
    units = {t.name: t.unit for t in md.typeDefinitions}
    print("| name | causality | variability | type | unit | start | description |")
    print("|---|---|---|---|---|---|---|")
    for v in md.modelVariables:
        if v.causality == "independent":
            continue
        n = 1
        for d in v.dimensions:
            n *= int(d.start)
        ty = v.type + (f"[{n}]" if v.dimensions else "")
        unit = units.get(v.declaredType.name) if v.declaredType else ""
        start = v.start if v.start is not None else ""
        if isinstance(start, str) and " " in start:
            start = start.split()[0] + " ×" + str(len(start.split()))
        if v.type == "String":
            start = f'"{start}"'
        desc = (v.description or "").replace("|", "\\|")
        print(f"| `{v.name}` | {v.causality} | {v.variability} | {ty} | {unit or ''} | {start} | {desc} |")


if __name__ == "__main__":
    main()
