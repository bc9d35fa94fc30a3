#!/usr/bin/env python3
"""Every path the repository cites must exist in a plain clone.

Scans the tracked text files (docs, comments, TOML, scripts) for
- citations of material outside the repository (the design notes and the thesis text that
  sat beside the checkout while the project was written): those facts belong in docs/;
- Markdown links to local files;
- path-like words (`autopilot/src/lib.rs`, `flight/hover.rs`, `docs/`): each must name a
  file or directory relative to the citing file's directory, one of its parents, or the
  `src/` directory of one of them (so `flight/hover.rs` in autopilot/src/lib.rs and in
  autopilot/README.md both resolve);
- bare file names (`hover.rs`): some tracked file must have that name.

Exit status 1 with one line per broken citation (and on a failed self-test of the checker).
Runs in well under a second of CPU.
"""
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SELF = os.path.relpath(os.path.abspath(__file__), ROOT)

# Outside the repository: a plain clone does not have them.
OUTSIDE = re.compile(r"\.\./shared\b|\bshared/(?:design|reference)\b|pacflyer-thesis\.txt")
MD_LINK = re.compile(r"\]\(([^)\s]+)\)")
EXT = r"(?:rs|md|toml|py|sh|xml|plan|waypoints|json|txt)"
PATHLIKE = re.compile(r"(?<![\w./~:*<>$-])((?:\.\.?/)*[A-Za-z0-9_.-]+(?:/[A-Za-z0-9_.-]+)+/?)")
BARE = re.compile(r"(?<![\w./~:*<>$-])([A-Za-z0-9_-]+\." + EXT + r")(?![\w/-])")
TOP = ("autopilot/", "plant/", "firmware/", "gcs-scripts/", "tests/", "docs/", ".ci/")
# Files of other projects that the text names on purpose (pymavlink, MAVProxy, ArduPilot,
# simavr, the toolchains).
EXTERNAL = {
    "mavutil.py", "mavlogdump.py", "mavproxy.py", "mavwp.py", "mavextra.py",
    "common.xml", "ardupilotmega.xml", "minimal.xml", "standard.xml",
}
SKIP_SUFFIX = (".lock", ".plan", ".waypoints", ".proptest-regressions", ".xml", ".parm", ".tlog")


def tracked_files():
    try:
        out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True,
                             check=True).stdout
        return [f for f in out.splitlines() if os.path.isfile(os.path.join(ROOT, f))]
    except (OSError, subprocess.CalledProcessError):
        files = []
        for d, dirs, names in os.walk(ROOT):
            dirs[:] = [x for x in dirs if x not in (".git", "target")]
            files += [os.path.relpath(os.path.join(d, n), ROOT) for n in names]
        return files


def resolves(rel_file, cited, names):
    cited = cited.rstrip("/")
    here = os.path.dirname(rel_file)
    bases = []
    while True:
        bases += [here, os.path.join(here, "src")]
        if here == "":
            break
        here = os.path.dirname(here)
    return any(os.path.exists(os.path.join(ROOT, b, cited)) for b in bases)


def comment_part(rel_file, line):
    """The prose of a line: all of it in Markdown, the comment in code (paths in code are
    checked by the compiler and the tests that use them)."""
    if rel_file.endswith(".md"):
        return line
    marker = "//" if rel_file.endswith(".rs") else "#"
    i = line.find(marker)
    return line[i:] if i >= 0 else ""


def check(rel_file, text, names):
    errors = []
    for lineno, full_line in enumerate(text.splitlines(), 1):
        def err(what):
            errors.append(f"{rel_file}:{lineno}: {what}")

        if OUTSIDE.search(full_line):
            err("cites material outside the repository (write the fact into docs/ and cite that): "
                + full_line.strip())
        line = comment_part(rel_file, full_line)
        if rel_file.endswith(".md"):
            for m in MD_LINK.finditer(line):
                target = m.group(1).split("#")[0]
                if target and not re.match(r"[a-z]+:", target) and not os.path.exists(
                        os.path.join(ROOT, os.path.dirname(rel_file), target)):
                    err(f"broken link ({target})")
        for m in PATHLIKE.finditer(line):
            p = m.group(1).rstrip(".,;:")
            after = line[m.end():m.end() + 1]
            # Shell invocations (./x.py run from some directory), build output, placeholders
            # (STATE_DIR/logs/), code (a/b(...)).
            if ("..." in p or p.startswith("./") or "target" in p.split("/")
                    or any(re.fullmatch(r"[A-Z][A-Z0-9_]+", c) for c in p.split("/"))
                    or after in ("(", "{", "*", ">")):
                continue
            if not (re.search(r"\." + EXT + r"$", p) or p.endswith("/") or p.startswith(TOP)):
                continue
            if not resolves(rel_file, p, names):
                err(f"no such path: {p}")
        for m in BARE.finditer(line):
            n = m.group(1)
            if n not in names and n not in EXTERNAL:
                err(f"no file named {n}")
    return errors


def self_test(names):
    """The checker itself must be able to fail: known-bad lines are reported, good ones not."""
    bad = {
        "autopilot/src/lib.rs": ("//! see " + "../sha" + "red/design/x.md and `flight/nowhere.rs`",
                                 ["outside the repository", "flight/nowhere.rs"]),
        "README.md": ("[gone](docs/nowhere.md) and `autopilot/src/vehicle/`",
                      ["broken link (docs/nowhere.md)", "autopilot/src/vehicle/"]),
    }
    good = {
        "autopilot/src/lib.rs": "//! see `flight/hover.rs`, docs/airframe.md and lib.rs",
        "README.md": "[airframe](docs/airframe.md), `autopilot/src/flight/`",
        "autopilot/README.md": "`src/flight/`, `flight/hover.rs`, [up](../README.md)",
    }
    for f, (line, wanted) in bad.items():
        found = check(f, line, names)
        assert all(any(w in e for e in found) for w in wanted), (f, found)
    for f, line in good.items():
        assert check(f, line, names) == [], (f, check(f, line, names))


def main():
    files = tracked_files()
    names = {os.path.basename(f) for f in files}
    self_test(names)
    errors = []
    for f in files:
        if f == SELF or f.endswith(SKIP_SUFFIX):
            continue
        try:
            with open(os.path.join(ROOT, f), encoding="utf-8") as fh:
                text = fh.read()
        except (UnicodeDecodeError, OSError):
            continue
        errors += check(f, text, names)
    for e in errors:
        print(e)
    if errors:
        print(f"{len(errors)} broken citation(s)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
