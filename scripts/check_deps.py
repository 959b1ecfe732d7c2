#!/usr/bin/python3
"""Checks that `make deps` gives a fresh Debian 12 every program the tests call.

A program the tests run (found in the test sources: RunProgram("x", ...),
`command -v x`, an absolute /usr/bin path) must belong to a Debian package
that scripts/deps.sh installs, or to one those pull in through Depends and
Pre-Depends only (deps.sh installs with --no-install-recommends), or to the
base system (Essential or Priority required). The front-end packages pinned
in web/package-lock.json must run on Debian 12's Node.js, the one deps.sh
installs on a machine without Node.js.

  /usr/bin/python3 scripts/check_deps.py [--without PKG ...] [--lock FILE]

--without drops packages from deps.sh's list and --lock reads another lock
file: the test of this check uses them to show that it fails where the
set-up would (xauth left out, a playwright-core that needs Node.js 20).
Prints one line per program and exits 1 naming each one that is missing.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys

TOP = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# Debian 12 (bookworm) ships Node.js 18 (18.19.0+dfsg-6~deb12u*, later
# 18.20.4 in point releases); deps.sh installs it where no node is found.
DEBIAN12_NODE_MAJOR = 18

# Programs that the programs the tests run call in turn, which no test
# source names: xvfb-run starts Xvfb and writes its cookie with xauth (only
# a Recommends of Debian's xvfb); the browser test's playwright-core starts
# /usr/bin/chromium.
CALLED_BY = {
    "xvfb-run": ["xauth", "Xvfb"],
    "node": [],
}

# Where the tests and the scripts that make test runs live.
SCAN_DIRS = ["tests", "src", "apps", "web/tests"]
SCAN_EXTS = (".cc", ".h", ".mjs", ".js", ".sh", ".txt")
PATTERNS = [
    re.compile(r'RunProgram\(\s*"([A-Za-z0-9_.+/-]+)"'),
    re.compile(r"command -v ([A-Za-z0-9_.+-]+)"),
    re.compile(r"['\"](/usr/bin/[A-Za-z0-9_.+-]+)['\"]"),
    re.compile(r"xdotool|xvfb-run"),
]
IGNORED = {"python3"}  # only /usr/bin/python3 (named by path) is meant


def programs_called():
    """Every program the test sources run, with the files that name it."""
    found = {}
    for d in SCAN_DIRS:
        for base, _, files in os.walk(os.path.join(TOP, d)):
            for f in files:
                if not f.endswith(SCAN_EXTS):
                    continue
                path = os.path.join(base, f)
                with open(path, encoding="utf-8", errors="replace") as fh:
                    text = fh.read()
                for pat in PATTERNS:
                    for m in pat.finditer(text):
                        name = m.group(1) if pat.groups else m.group(0)
                        if name in IGNORED:
                            continue
                        found.setdefault(name, set()).add(
                            os.path.relpath(path, TOP))
    for prog, callees in CALLED_BY.items():
        if prog in found:
            for c in callees:
                found.setdefault(c, set()).add("called by " + prog)
    return found


def deps_packages(without):
    out = subprocess.run(["bash", os.path.join(TOP, "scripts/deps.sh"),
                          "--list"], capture_output=True, text=True,
                         check=True).stdout.split()
    return [p for p in out if p not in without]


def apt_depends(packages):
    """{package: [[alternative, ...], ...]} of Depends and Pre-Depends, for
    packages and everything they may pull in (one apt-cache call)."""
    cmd = ["apt-cache", "depends", "--recurse", "--no-recommends", "--no-suggests",
           "--no-conflicts", "--no-breaks", "--no-replaces", "--no-enhances",
           *packages]
    text = subprocess.run(cmd, capture_output=True, text=True).stdout
    deps, cur, alt = {}, None, []
    for line in text.splitlines():
        if not line.startswith(" "):
            cur = line.strip().strip("<>")
            deps.setdefault(cur, [])
            alt = []
            continue
        m = re.match(r"\s*(\|?)(Pre)?Depends: <?([^>\s]+)>?", line)
        if m:
            alt.append(m.group(3))
            if not m.group(1):  # the last of a group of alternatives
                deps[cur].append(alt)
                alt = []
        elif line.startswith("    ") and deps.get(cur):
            # A provider of the virtual package just named.
            deps[cur][-1].append(line.strip().strip("<>"))
    return deps


def installed_packages():
    """The names of the packages installed here (with and without :arch)."""
    text = subprocess.run(["dpkg-query", "-W", "-f=${Package} ${Status}\n"],
                          capture_output=True, text=True).stdout
    names = set()
    for line in text.splitlines():
        if line.endswith("install ok installed"):
            name = line.split()[0]
            names.update({name, name.split(":")[0]})
    return names


def closure(roots):
    """What apt installs for roots without recommends: for each group of
    alternatives, the first one installed here (what apt picked)."""
    here = installed_packages()
    graph = apt_depends(roots)
    seen, todo = set(), list(roots)
    while todo:
        pkg = todo.pop()
        if pkg in seen:
            continue
        seen.add(pkg)
        for group in graph.get(pkg, []):
            todo.append(next((a for a in group if a.split(":")[0] in here),
                             group[0]))
    return seen


def owner(path):
    """The Debian package that holds path (usrmerge: try /bin as well)."""
    real = os.path.realpath(path)
    for p in dict.fromkeys([path, real, re.sub(r"^/usr", "", path),
                            re.sub(r"^/usr", "", real)]):
        r = subprocess.run(["dpkg-query", "-S", p], capture_output=True,
                           text=True)
        if r.returncode == 0:
            line = r.stdout.splitlines()[-1]
            return line.split(":")[0].split(",")[0].strip()
    return None


def base_system(pkg):
    r = subprocess.run(["dpkg-query", "-W", "-f=${Essential} ${Priority}",
                        pkg], capture_output=True, text=True)
    return r.returncode == 0 and (r.stdout.startswith("yes")
                                  or r.stdout.endswith("required"))


def node_engines(lock_path):
    """[(package, engines.node)] of every package in the lock that says."""
    with open(lock_path, encoding="utf-8") as fh:
        lock = json.load(fh)
    out = []
    for name, meta in lock.get("packages", {}).items():
        eng = (meta.get("engines") or {}).get("node")
        if name and eng:
            out.append((name.replace("node_modules/", ""), eng))
    return out


def accepts_major(spec, major):
    """Whether an engines.node range accepts Node.js major.x.y (the forms
    npm packages use: >=N, ^N, N.x, ranges joined with || and spaces)."""
    for alt in spec.split("||"):
        ok = True
        for term in alt.split():
            m = re.match(r"(>=|>|<=|<|\^|~|=)?v?(\d+)", term)
            if not m:
                continue
            op, n = m.group(1) or "=", int(m.group(2))
            ok &= {">=": major >= n, ">": major > n, "<=": major <= n,
                   "<": major < n, "^": major == n, "~": major == n,
                   "=": major == n}[op]
        if ok:
            return True
    return False


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--without", action="append", default=[])
    ap.add_argument("--lock", default=os.path.join(TOP, "web/package-lock.json"))
    args = ap.parse_args()

    problems = []
    pkgs = deps_packages(set(args.without))
    have = closure(pkgs)
    for prog, where in sorted(programs_called().items()):
        path = prog if prog.startswith("/") else shutil.which(prog)
        how = ", ".join(sorted(where))
        if not path or not os.path.exists(path):
            problems.append(f"{prog} (run by {how}) is not installed here; "
                            "make deps should install it")
            continue
        pkg = owner(path)
        if pkg is None:
            problems.append(f"{prog} ({path}) belongs to no Debian package")
        elif pkg in have:
            print(f"ok {prog}: {pkg}, installed by scripts/deps.sh")
        elif base_system(pkg):
            print(f"ok {prog}: {pkg}, in every Debian 12 base system")
        else:
            problems.append(
                f"{prog} (run by {how}) comes from the package {pkg}, which "
                "scripts/deps.sh does not install (nor anything it depends on)")
    for name, spec in node_engines(args.lock):
        if accepts_major(spec, DEBIAN12_NODE_MAJOR):
            print(f"ok npm {name}: node {spec} runs on Debian 12's Node.js "
                  f"{DEBIAN12_NODE_MAJOR}")
        else:
            problems.append(
                f"{os.path.relpath(args.lock, TOP)}: {name} needs node {spec}; "
                f"Debian 12 ships Node.js {DEBIAN12_NODE_MAJOR}")
    for p in problems:
        print("missing: " + p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
