#!/usr/bin/python3
"""Runs every command line of the given Markdown files as written.

  check_doc_commands.py --source DIR --build DIR FILE.md [FILE.md ...]

Each ```sh block's lines (a trailing backslash joins the next line; a
trailing comment is dropped) and each ```python block run in order, from
a scratch copy of the project's folder: `build/` and `examples/` are links
to the real ones and `../shared` to the real data, so `build/stereocell
... ../shared/data/...` runs exactly as printed and its outputs land in
the scratch folder. Set-up lines (`make ...`) are not run (make test is
what runs this). `stereocell serve` runs until it answers on its port,
then is stopped (not run when its port is taken). A command run once
is not run again where another file repeats it. A command that exits non-zero fails the check, naming the
file, the line and the command. Exits 77 (skipped) without ../shared/data.
"""
import argparse
import os
import re
import shlex
import subprocess
import sys
import tempfile
import time
import urllib.request

SKIP = 77


def blocks(path):
    """(language, first line number, text) of each fenced block."""
    out, lang, start, lines = [], None, 0, []
    for n, line in enumerate(open(path, encoding="utf-8"), 1):
        fence = re.match(r"^\s*```(\w*)\s*$", line)
        if fence and lang is None:
            lang, start, lines = fence.group(1), n + 1, []
        elif fence:
            out.append((lang, start, lines))
            lang = None
        elif lang is not None:
            lines.append(line.rstrip("\n"))
    return out


def commands(lines, start):
    """(line number, command) of a sh block: continuations joined."""
    out, buf, first = [], "", None
    for k, line in enumerate(lines):
        text = line.strip()
        if first is None:
            first = start + k
        if text.endswith("\\"):
            buf += text[:-1] + " "
            continue
        buf += text
        cmd = re.sub(r"\s+#.*$", "", buf).strip()
        if cmd and not cmd.startswith("#"):
            out.append((first, cmd))
        buf, first = "", None
    cmd = re.sub(r"\s+#.*$", "", buf).strip()
    if cmd:
        out.append((first, cmd))
    return out


def serve(cmd, env, cwd):
    port = re.search(r"--port\s+(\d+)", cmd)
    url = f"http://127.0.0.1:{port.group(1) if port else 8080}/"
    proc = subprocess.Popen(cmd, shell=True, cwd=cwd, env=env,
                            stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.time() + 30
        while time.time() < deadline:
            if proc.poll() is not None:
                return proc.returncode, proc.stderr.read().decode()
            try:
                urllib.request.urlopen(url, timeout=1).read()
            except OSError:
                time.sleep(0.2)
                continue
            # An answer counts only while ours still runs (not another
            # server's on a port ours failed to take).
            time.sleep(0.5)
            if proc.poll() is None:
                return 0, ""
            return proc.returncode, proc.stderr.read().decode()
        return 1, f"no answer on {url} within 30 s"
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, 15)
            proc.wait()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--source", required=True)
    ap.add_argument("--build", required=True)
    ap.add_argument("files", nargs="+")
    args = ap.parse_args()
    data = os.path.join(os.path.dirname(os.path.abspath(args.source)),
                        "shared")
    if not os.path.isdir(os.path.join(data, "data")):
        print(f"skipped: {data}/data not found")
        return SKIP
    scratch = tempfile.mkdtemp(prefix="stereocell_docs_")
    project = os.path.join(scratch, "project")
    os.makedirs(project)
    os.symlink(data, os.path.join(scratch, "shared"))
    os.symlink(os.path.abspath(args.build), os.path.join(project, "build"))
    os.symlink(os.path.join(os.path.abspath(args.source), "examples"),
               os.path.join(project, "examples"))
    env = dict(os.environ)
    env["PYTHONPATH"] = os.path.join(project, "build", "python")
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    failures, ran, done = [], 0, {}
    for path in args.files:
        name = os.path.relpath(path, args.source)
        for lang, start, lines in blocks(path):
            if lang == "python":
                todo = [(start, ["/usr/bin/python3", "-c", "\n".join(lines)])]
            elif lang == "sh":
                todo = [(n, c) for n, c in commands(lines, start)
                        if not c.startswith("make ")]
            else:
                continue
            for n, cmd in todo:
                shown = cmd if isinstance(cmd, str) else "python block"
                if isinstance(cmd, str) and cmd in done:
                    print(f"{name}:{n}: the same as {done[cmd]}, run there")
                    continue
                if isinstance(cmd, str):
                    done[cmd] = f"{name}:{n}"
                t0 = time.time()
                if isinstance(cmd, str) and " serve " in f" {cmd} ":
                    rc, err = serve(cmd, env, project)
                    if rc != 0 and "in use" in err:
                        print(f"{name}:{n}: not run, its port is taken: "
                              f"{shown}")
                        continue
                else:
                    try:
                        p = subprocess.run(
                            cmd, shell=isinstance(cmd, str), cwd=project,
                            env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, timeout=600)
                        rc = p.returncode
                        err = p.stderr.decode(errors="replace")
                    except subprocess.TimeoutExpired:
                        rc, err = 124, "no end within 600 s"
                ran += 1
                status = "ok" if rc == 0 else f"FAILED (exit {rc})"
                print(f"{name}:{n}: {status} in {time.time() - t0:.1f} s: "
                      f"{shown[:150]}")
                if rc != 0:
                    tail = err.strip().splitlines()[-3:]
                    failures.append(f"{name}:{n}: exit {rc}: {shown}\n    " +
                                    "\n    ".join(tail))
    print(f"{ran} commands run, {len(failures)} failed (scratch {scratch})")
    for f in failures:
        print(f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
