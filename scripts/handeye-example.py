#!/usr/bin/python3
"""Writes the input of the reference's hand-eye experiment (docs/method.md §3, §5) for
vsgrasp-handeye: six known arm movements with the base still, each with the
camera's view of a fixed calibration board.

    scripts/handeye-example.py BUILD_DIR OUT.json [--noise-rad R] [--noise-cm C] [--seed N]

The arm poses come from the project's own forward kinematics (vsgrasp-kin fk),
the camera mounting ee_T_cam and the board pose are chosen here and written to
OUT.truth.json, so a user can compare vsgrasp-handeye's answer with the truth.
The camera poses get Gaussian noise (default 0.002 rad, 0.05 cm), as a real
board detection would.
"""

import argparse
import json
import subprocess
import sys

import numpy as np


def rot(axis, angle):
    c, s = np.cos(angle), np.sin(angle)
    if axis == "x":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def transform(R, p):
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def small_rotation(rng, sigma):
    w = rng.normal(0, sigma, 3)
    angle = np.linalg.norm(w)
    if angle == 0:
        return np.eye(3)
    k = w / angle
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("out")
    ap.add_argument("--noise-rad", type=float, default=0.002)
    ap.add_argument("--noise-cm", type=float, default=0.05)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)

    # The camera sits 6 cm along the tool's approach axis and 4 cm to the side,
    # looking along it (a mounting like the reference's, chosen here).
    ee_T_cam = transform(rot("z", np.pi / 2) @ rot("x", 0.05), [4.0, 0.0, 6.0])
    # Six known arm movements (theta4..theta6), base still at d2 = 1 cm.
    arm = [(0.9, 0.0, 0.4), (1.0, 0.2, 0.3), (0.8, -0.25, 0.5), (1.1, 0.1, 0.6),
           (0.95, -0.1, 0.2), (0.85, 0.3, 0.45)]
    base_T_ee = []
    for t4, t5, t6 in arm:
        out = subprocess.run([f"{args.build}/bin/vsgrasp-kin", "fk", "0", "1", "0",
                              str(t4), str(t5), str(t6)], check=True, capture_output=True,
                             text=True).stdout
        base_T_ee.append(np.array(json.loads(out)["T"]))
    # The board: in front of the first camera pose, 40 cm along its optical axis.
    base_T_cam0 = base_T_ee[0] @ ee_T_cam
    base_T_board = base_T_cam0 @ transform(rot("x", 0.2) @ rot("y", -0.1), [-4.4, -4.4, 40.0])

    poses = []
    for T in base_T_ee:
        cam_T_board = np.linalg.inv(T @ ee_T_cam) @ base_T_board
        noisy = transform(small_rotation(rng, args.noise_rad) @ cam_T_board[:3, :3],
                          cam_T_board[:3, 3] + rng.normal(0, args.noise_cm, 3))
        poses.append({"base_T_ee": {"T": T.tolist()}, "cam_T_target": {"T": noisy.tolist()}})
    with open(args.out, "w") as f:
        json.dump({"poses": poses}, f, indent=1)
    truth = args.out[:-5] + ".truth.json" if args.out.endswith(".json") else args.out + ".truth"
    with open(truth, "w") as f:
        json.dump({"ee_T_cam": {"T": ee_T_cam.tolist()}}, f, indent=1)
    print(truth)


if __name__ == "__main__":
    sys.exit(main())
