#!/usr/bin/python3
"""Include direction of include/mcpc: every header includes only its own folder and the layers below.

    scripts/check_layers.py [ROOT]     check ROOT/include/mcpc (ROOT: the repository by default)
    scripts/check_layers.py --self-test

The layers, lowest first (a folder's detail/ belongs to the folder):

    config <- math <- hal <- preview, contact <- stabilizer, robot, motion, mpc <- control <- sim <- mujoco

A header may include headers of its own folder and of any lower layer; folders of one layer do not
include each other. hal sits below preview and contact because its limbs (hal/limb.hpp) are the one
limb vocabulary that contacts are tagged with. mpc (the constrained centroidal MPC) needs both
preview's references and contact's wrench cones. mujoco sits above sim because the MuJoCo backend uses sim's sensor noise and
motion input, and sim (the backend-free simulation) must not need MuJoCo. The umbrella header
mcpc/mcpc.hpp may include everything. A header whose first line carries the marker
"mcpc-forwarding-header" is a deprecated path kept for one release: it is exempt, but it must
include exactly one mcpc header. A folder that is not in the table, or another header at the top
of include/mcpc, is an error, so a new folder is placed in the table deliberately.

Exit status 0 when every include points down, 1 with one line per offending include otherwise.
"""
import os
import re
import sys
import tempfile

LAYERS = [
    ["config"],
    ["math"],
    ["hal"],
    ["preview", "contact"],
    ["stabilizer", "robot", "motion", "mpc"],
    ["control"],
    ["sim"],
    ["mujoco"],
]
RANK = {folder: rank for rank, folders in enumerate(LAYERS) for folder in folders}
UMBRELLA = "mcpc.hpp"
MARKER = "mcpc-forwarding-header"
INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]mcpc/([^">]+)[">]')


def allowed(folder):
    """The folders a header of `folder` may include."""
    return sorted(f for f in RANK if f == folder or RANK[f] < RANK[folder])


def check(root):
    base = os.path.join(root, "include", "mcpc")
    errors = []
    headers = 0
    for dirpath, _, names in os.walk(base):
        for name in sorted(names):
            if not name.endswith((".hpp", ".h")):
                continue
            path = os.path.join(dirpath, name)
            rel = os.path.relpath(path, base).replace(os.sep, "/")
            shown = "include/mcpc/" + rel
            with open(path, encoding="utf-8") as f:
                lines = f.read().splitlines()
            includes = [(n + 1, m.group(1)) for n, line in enumerate(lines)
                        for m in [INCLUDE.match(line)] if m]
            headers += 1
            if lines and MARKER in lines[0]:
                if len(includes) != 1:
                    errors.append(f"{shown}: a forwarding header must include exactly one mcpc "
                                  f"header (it includes {len(includes)})")
                continue
            if "/" not in rel:
                if rel != UMBRELLA:
                    errors.append(f"{shown}: only {UMBRELLA} and forwarding headers may sit at "
                                  f"the top of include/mcpc (put it in a layer's folder)")
                continue
            folder = rel.split("/")[0]
            if folder not in RANK:
                errors.append(f"{shown}: folder '{folder}' is not in the layer table of "
                              f"scripts/check_layers.py")
                continue
            for line_no, target in includes:
                target_folder = target.split("/")[0] if "/" in target else None
                if target_folder is None:
                    ok = False
                    reason = "a top-level header (the umbrella or a deprecated path): include " \
                             "the header of its layer"
                elif target_folder not in RANK:
                    ok = False
                    reason = f"folder '{target_folder}' is not in the layer table"
                else:
                    ok = target_folder == folder or RANK[target_folder] < RANK[folder]
                    reason = (f"layer of '{target_folder}' is not below '{folder}'; {folder}/ may "
                              f"include: {', '.join(allowed(folder))}")
                if not ok:
                    errors.append(f"{shown}:{line_no}: includes mcpc/{target}: {reason}")
    return headers, errors


def self_test():
    """The check must fail on an upward, a sideways and an unplaced include, and pass the rest."""
    cases = {
        "hal/ok.hpp": '#include "mcpc/math/so3.hpp"\n#include "mcpc/config/abi.hpp"\n',
        "control/detail/ok_impl.hpp": '#include "mcpc/control/ok.hpp"\n#include "mcpc/robot/x.hpp"\n',
        "controller.hpp": f"// {MARKER}: deprecated\n#pragma once\n#include \"mcpc/control/x.hpp\"\n",
        UMBRELLA: '#include "mcpc/mujoco/x.hpp"\n',
        "math/up.hpp": '#include <mcpc/control/controller.hpp>\n',
        "robot/side.hpp": '#include "mcpc/motion/x.hpp"\n',
        "stabilizer/old.hpp": '#include "mcpc/controller.hpp"\n',
        "extra/x.hpp": "#pragma once\n",
        "loose.hpp": "#pragma once\n",
    }
    expected = {"include/mcpc/math/up.hpp:1", "include/mcpc/robot/side.hpp:1",
                "include/mcpc/stabilizer/old.hpp:1", "include/mcpc/extra/x.hpp",
                "include/mcpc/loose.hpp"}
    with tempfile.TemporaryDirectory() as tmp:
        for rel, text in cases.items():
            path = os.path.join(tmp, "include", "mcpc", rel)
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(path, "w", encoding="utf-8") as f:
                f.write(text)
        _, errors = check(tmp)
    found = {e.split(": ")[0] for e in errors}
    if found != expected:
        print("check_layers self-test: expected errors at", sorted(expected), "got:")
        for e in errors:
            print("  " + e)
        return 1
    print(f"check_layers self-test: the {len(expected)} planted violations are reported, "
          f"nothing else")
    return 0


def main(argv):
    if argv[1:] == ["--self-test"]:
        return self_test()
    root = argv[1] if len(argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                        "..")
    headers, errors = check(root)
    for e in errors:
        print(e)
    if errors:
        print(f"check_layers: {len(errors)} include(s) against the layers in {headers} headers")
        return 1
    print(f"check_layers: {headers} headers, every include points down the layers")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
