#!/usr/bin/env python3
"""Parameters: list, get, set, and save/load ``.parm`` files (``NAME VALUE`` lines, the format
MAVProxy's ``param save`` and Mission Planner write).

    python3 params.py list
    python3 params.py set SCHED_OUTER_HZ 40
    python3 params.py save my.parm
    python3 params.py load my.parm          # sets every parameter that differs"""

import argparse
import sys

import gcslib


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--connect", default="udpin:0.0.0.0:14550")
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("list")
    g = sub.add_parser("get")
    g.add_argument("name")
    s = sub.add_parser("set")
    s.add_argument("name")
    s.add_argument("value", type=float)
    sv = sub.add_parser("save")
    sv.add_argument("file")
    ld = sub.add_parser("load")
    ld.add_argument("file")
    a = ap.parse_args()

    m = gcslib.connect(a.connect)
    if a.cmd == "list":
        for name, v in sorted(gcslib.param_list(m).items()):
            print(f"{name:<16} {v:.9g}")
    elif a.cmd == "get":
        print(gcslib.param_get(m, a.name))
    elif a.cmd == "set":
        got = gcslib.param_set(m, a.name, a.value)
        print(f"{a.name} = {got:.9g}")
        if got != a.value:
            sys.exit(f"refused: {a.name} stays {got:.9g} (out of range?)")
    elif a.cmd == "save":
        values = gcslib.param_list(m)
        gcslib.write_parm_file(a.file, values)
        print(f"saved {len(values)} parameters to {a.file}")
    elif a.cmd == "load":
        want = gcslib.read_parm_file(a.file)
        have = gcslib.param_list(m)
        failed = []
        for name, v in sorted(want.items()):
            if name not in have:
                print(f"skip {name}: no such parameter")
                continue
            if have[name] != v and gcslib.param_set(m, name, v) != v:
                failed.append(name)
        if failed:
            sys.exit(f"refused: {', '.join(failed)}")
        print(f"loaded {a.file}")


if __name__ == "__main__":
    main()
