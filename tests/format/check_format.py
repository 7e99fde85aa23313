#!/usr/bin/env python3
"""Fails when a C or C++ file of the tree is not formatted as .clang-format says.

    check_format.py CLANG_FORMAT ROOT          list every file clang-format would change
    check_format.py CLANG_FORMAT --self-test   check that a misformatted file is caught

The files are those git tracks under ROOT (or, outside a git checkout, every
source file outside build folders). Fix a reported file with
`clang-format-14 -i FILE`.
"""

import os
import shutil
import subprocess
import sys
import tempfile

SUFFIXES = (".h", ".hh", ".hpp", ".c", ".cc", ".cpp")


def source_files(root):
    try:
        out = subprocess.run(["git", "-C", root, "ls-files", "--cached", "--others",
                              "--exclude-standard"], check=True, capture_output=True, text=True)
        files = out.stdout.split()
    except (OSError, subprocess.CalledProcessError):
        files = []
        for dirpath, dirnames, filenames in os.walk(root):
            dirnames[:] = [d for d in dirnames if d != ".git" and not d.startswith("build")]
            files += [os.path.relpath(os.path.join(dirpath, f), root) for f in filenames]
    return sorted(f for f in files if f.endswith(SUFFIXES)
                  and os.path.isfile(os.path.join(root, f)))


def misformatted(clang_format, root, files):
    bad = []
    for i in range(0, len(files), 50):
        batch = files[i:i + 50]
        r = subprocess.run([clang_format, "--dry-run", "--Werror", "--style=file"] + batch,
                           cwd=root, capture_output=True, text=True)
        if r.returncode != 0:
            # One "file:line:col: error: code should be clang-formatted" per change.
            for line in r.stderr.splitlines():
                if "error:" in line:
                    name = line.split(":", 1)[0]
                    if name not in bad:
                        bad.append(name)
            if not bad:
                raise RuntimeError(f"{clang_format} failed: {r.stderr.strip()}")
    return bad


def self_test(clang_format, root):
    with tempfile.TemporaryDirectory() as tmp:
        shutil.copy(os.path.join(root, ".clang-format"), tmp)
        with open(os.path.join(tmp, "good.cc"), "w") as f:
            f.write("int Add(int a, int b) { return a + b; }\n")
        with open(os.path.join(tmp, "bad.cc"), "w") as f:
            f.write("int Add( int a,int b ){return a+b;}\n")
        found = misformatted(clang_format, tmp, ["bad.cc", "good.cc"])
    if found != ["bad.cc"]:
        print(f"self-test FAILED: expected ['bad.cc'] reported, got {found}")
        return 1
    print("self-test passed: the misformatted file is reported, the formatted one is not")
    return 0


def main(argv):
    if len(argv) != 3:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    clang_format = argv[1]
    if shutil.which(clang_format) is None:
        print(f"format: {clang_format} not found; run scripts/install-deps "
              f"(package clang-format-14)")
        return 1
    if argv[2] == "--self-test":
        return self_test(clang_format, os.path.dirname(os.path.dirname(
            os.path.dirname(os.path.abspath(__file__)))))
    root = argv[2]
    files = source_files(root)
    bad = misformatted(clang_format, root, files)
    for name in bad:
        print(f"{name}: not formatted (clang-format-14 -i {name})")
    if bad:
        print(f"format: {len(bad)} of {len(files)} files not formatted as .clang-format says")
        return 1
    print(f"format: all {len(files)} C/C++ files formatted")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
