#!/usr/bin/env python3
"""Keeps the layers of the tree pointing down.

Reads every `#include "..."` of the C and C++ files under ROOT and fails, naming
the file and line, on an include that points against the allowed direction:

    lcmtypes/                  the protocol                  (bottom)
    common/<part>/             the ground floor              uses lcmtypes/ and the parts below it
    perception/ controller/    the processes                 use lcmtypes/ and common/ only,
    simulator/  drivers/                                     never one another
    tools/                     command-line tools            may use anything but tests/
    tests/                     tests and benchmarks          may use anything

A folder that is not in the table is an error too, so that a new folder gets a
place in the layers before it gets code.

    check_layers.py ROOT          check the tree at ROOT; exit 1 on a violation
    check_layers.py --self-test   check that a wrong include is caught
"""

import os
import re
import sys
import tempfile

# Every part of the ground floor, with the parts it may use (besides itself).
COMMON = {
    "common/base": set(),
    "common/math": {"common/base"},
    "common/handeye_opencv": {"common/base", "common/math"},
    "common/runtime": {"lcmtypes", "common/base", "common/math"},
    "common/io": {"lcmtypes", "common/base", "common/math"},
    "common/mark": {"common/base"},
    "common/serial": {"common/base"},
    "common/can": {"common/base", "common/serial"},
    "common/m5": {"common/base", "common/can"},
    "common/arcos": {"common/base"},
    "common/task": {"lcmtypes"},
}
PROCESSES = ("perception", "controller", "simulator", "drivers")
GROUND = {"lcmtypes"} | set(COMMON)


def allowed_targets(part):
    """The parts `part` may include, or None when it is not in the table."""
    if part == "lcmtypes":
        return {"lcmtypes"}
    if part in COMMON:
        return COMMON[part] | {part}
    if part in PROCESSES:
        return GROUND | {part}
    if part == "tools":
        return GROUND | set(PROCESSES) | {"tools"}
    if part == "tests":
        return GROUND | set(PROCESSES) | {"tools", "tests"}
    return None


def part_of(path):
    """The layer part of a repository-relative path: 'common/x' or a top folder."""
    pieces = path.split("/")
    if pieces[0] == "vsgrasp_lcm":  # the headers lcm-gen makes of lcmtypes/*.lcm
        return "lcmtypes"
    if pieces[0] == "common" and len(pieces) > 2:
        return "common/" + pieces[1]
    return pieces[0]


SOURCE_SUFFIXES = (".h", ".hh", ".hpp", ".c", ".cc", ".cpp")
SKIP_DIRS = {".git", "build"}
INCLUDE = re.compile(r'^\s*#\s*include\s*"([^"]+)"')


def source_files(root):
    for dirpath, dirnames, filenames in os.walk(root):
        rel_dir = os.path.relpath(dirpath, root)
        # Build folders are generated (build/, build-*/, anything with a CMakeCache).
        dirnames[:] = sorted(
            d for d in dirnames
            if d not in SKIP_DIRS and not d.startswith("build")
            and not os.path.exists(os.path.join(dirpath, d, "CMakeCache.txt")))
        if rel_dir == ".":
            continue  # files at the top (none are sources) belong to no layer
        for name in sorted(filenames):
            if name.endswith(SOURCE_SUFFIXES):
                yield os.path.normpath(os.path.join(rel_dir, name))


def check(root):
    """Returns the violations as 'file:line: message' strings."""
    problems = []
    for rel in source_files(root):
        part = part_of(rel)
        allowed = allowed_targets(part)
        if allowed is None:
            problems.append(f"{rel}:1: folder '{part}' has no place in the layers "
                            f"(add it to tests/layering/check_layers.py)")
            continue
        with open(os.path.join(root, rel), encoding="utf-8", errors="replace") as f:
            for number, line in enumerate(f, 1):
                m = INCLUDE.match(line)
                if not m:
                    continue
                target = m.group(1)
                if "/" not in target:
                    continue  # a file beside it, or a system-style name: no layer crossed
                target_part = part_of(target)
                if target_part not in allowed:
                    problems.append(
                        f"{rel}:{number}: '{part}' must not include \"{target}\" "
                        f"('{target_part}' is not below it)")
    return problems


def self_test():
    """A tree with one include of each wrong kind must fail on exactly those."""
    files = {
        "common/math/ok.h": '#include "common/base/assert.h"\n',
        "common/math/up.cc": '#include <vector>\n#include "perception/ring_detector.h"\n',
        "simulator/sideways.cc": '#include "common/mark/mark.h"\n#include "perception/x.h"\n',
        "controller/tool.cc": '#include "tools/common/cli.h"\n',
        "tools/fine.cc": '#include "simulator/world.h"\n#include "tests/x.h"\n',
        "newfolder/x.cc": "int x;\n",
    }
    expected = {
        "common/math/up.cc:2", "simulator/sideways.cc:2", "controller/tool.cc:1",
        "tools/fine.cc:2", "newfolder/x.cc:1",
    }
    with tempfile.TemporaryDirectory() as root:
        for rel, text in files.items():
            os.makedirs(os.path.join(root, os.path.dirname(rel)), exist_ok=True)
            with open(os.path.join(root, rel), "w") as f:
                f.write(text)
        found = {p.split(": ")[0] for p in check(root)}
    if found != expected:
        print(f"self-test FAILED: expected violations {sorted(expected)}, got {sorted(found)}")
        return 1
    print(f"self-test passed: {len(expected)} wrong includes caught, the right ones accepted")
    return 0


def main(argv):
    if argv[1:] == ["--self-test"]:
        return self_test()
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[-2].strip(), file=sys.stderr)
        return 2
    problems = check(argv[1])
    for p in problems:
        print(p)
    if problems:
        print(f"layering: {len(problems)} include(s) against the layers' direction")
        return 1
    print("layering: every include points down")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
