#!/usr/bin/env python3
"""Regenerates the accuracy table of docs/calibration.md ("Mounting"): `omnistereo calibrate
mounting` on synthetic floor boards whose true mounting is known, over several noise seeds.

usage: scripts/mounting-accuracy.py [--bin build/bin/omnistereo] [--seeds 10] [--images]

Each case synthesizes a set (calibrate mounting --synthesize), solves it, and compares the written
rig with truth_rig.yaml through the JSON report. Placement errors are added to the measured
placements given to the solver (the synthesized corners use the true ones), and the solver is
given their sigma. Prints a Markdown table of the largest error over the seeds.
"""
import argparse
import json
import math
import os
import random
import subprocess
import tempfile

PLACES = [(2.2, 1.0, 0.0), (-1.0, 2.8, 0.0), (0.0, -1.8, 0.0), (-4.2, 0.6, 90.0), (2.4, -1.2, 0.0),
          (-4.2, -1.6, 90.0)]
TRUTH = "0.05,0.2,4.42,3,1.5,-1"


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"failed ({r.returncode}): {' '.join(cmd)}\n{r.stdout}{r.stderr}")
    return r.stdout


def truth_angles(binary, d):
    # The truth's mounting: solve the noise-free corners of the true placements.
    run([binary, "--quiet", "calibrate", "mounting", "--synthesize", d + "/exact", "--true-mounting", TRUTH,
         "--noise", "0"] + place_args(PLACES[:4]))
    run([binary, "--quiet", "calibrate", "mounting", "--rig", d + "/exact/rig.yaml", "--corners",
         d + "/exact/floor_corners.yaml", "--board", "9x6", "--square", "0.15", "--out", d + "/exact/out.yaml",
         "--report", d + "/exact/report.json"] + place_args(PLACES[:4]))
    return json.load(open(d + "/exact/report.json"))["mounting"]


def place_args(places):
    out = []
    for x, y, yaw in places:
        out += ["--board-origin", f"{x},{y}", "--board-yaw", f"{yaw}"]
    return out


def case(binary, d, truth, boards, noise, pos_err_m, yaw_err_deg, seeds, images, held):
    worst = {"height": 0.0, "tilt": 0.0, "yaw": 0.0, "sigma_h": 0.0, "sigma_t": 0.0}
    places = PLACES[:boards]
    # The solver is told how well the places were measured (its defaults when they were exact).
    if held:
        extra = ["--placement-sigma-m", "0"]
    elif pos_err_m > 0:
        extra = ["--placement-sigma-m", str(pos_err_m), "--placement-sigma-deg", str(yaw_err_deg)]
    else:
        extra = []
    for seed in range(1, seeds + 1):
        s = f"{d}/s{boards}_{noise}_{pos_err_m}_{images}_{held}_{seed}"
        run([binary, "--quiet", "calibrate", "mounting", "--synthesize", s, "--true-mounting", TRUTH,
             "--noise", str(noise), "--seed", str(seed)] + (["--render"] if images else []) + place_args(places))
        rng = random.Random(seed)
        measured = [(x + rng.gauss(0, pos_err_m), y + rng.gauss(0, pos_err_m), yaw + rng.gauss(0, yaw_err_deg))
                    for x, y, yaw in places]
        inputs = []
        if images:
            for i in range(boards):
                inputs += ["--image", f"{s}/floor_{i}.png"]
        else:
            inputs = ["--corners", s + "/floor_corners.yaml"]
        run([binary, "--quiet", "calibrate", "mounting", "--rig", s + "/rig.yaml", "--board", "9x6", "--square",
             "0.15", "--out", s + "/out.yaml", "--report", s + "/report.json"] + inputs + place_args(measured) + extra)
        rep = json.load(open(s + "/report.json"))
        m = rep["mounting"]
        worst["height"] = max(worst["height"], abs(m["height_m"] - truth["height_m"]))
        worst["tilt"] = max(worst["tilt"], abs(m["tilt_deg"] - truth["tilt_deg"]))
        dy = (m["yaw_deg"] - truth["yaw_deg"] + 180) % 360 - 180
        worst["yaw"] = max(worst["yaw"], abs(dy))
        worst["sigma_h"] = max(worst["sigma_h"], rep["sigma"]["height_m"])
        worst["sigma_t"] = max(worst["sigma_t"], rep["sigma"]["tilt_deg"])
    return worst


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="build/bin/omnistereo")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--images", action="store_true", help="also the rendered-image cases (slower)")
    a = ap.parse_args()
    binary = os.path.abspath(a.bin)
    with tempfile.TemporaryDirectory() as d:
        truth = truth_angles(binary, d)
        cases = [  # boards, corner noise px, placement error (1 sigma) m and deg, from images, held
            (4, 0.3, 0.0, 0.0, False, True), (4, 0.3, 0.0, 0.0, False, False),
            (4, 0.3, 0.01, 0.5, False, True), (4, 0.3, 0.01, 0.5, False, False),
            (4, 0.3, 0.02, 1.0, False, False), (6, 0.3, 0.01, 0.5, False, False),
            (3, 0.3, 0.01, 0.5, False, False), (2, 0.3, 0.0, 0.0, False, True),
            (1, 0.3, 0.0, 0.0, False, False), (1, 0.1, 0.0, 0.0, False, False)]
        if a.images:
            cases += [(4, 0.0, 0.0, 0.0, True, True), (4, 0.0, 0.0, 0.0, True, False),
                      (4, 0.0, 0.01, 0.5, True, False)]
        print(f"True mounting {TRUTH} (x, y, height m, yaw, pitch, roll deg): height {truth['height_m']:.4f} m, "
              f"tilt {truth['tilt_deg']:.3f} deg; largest error over {a.seeds} seeds\n")
        print("| boards | input | corner noise | placement error (1 sigma) | places | height | tilt | yaw | reported 1-sigma height, tilt |")
        print("|---|---|---|---|---|---|---|---|---|")
        for boards, noise, pe, ye, images, held in cases:
            w = case(binary, d, truth, boards, noise, pe, ye, a.seeds, images, held)
            inp = "rendered images" if images else "corners"
            nz = "image noise 2 DN" if images else f"{noise} px"
            pl = f"{pe * 100:.0f} cm, {ye} deg" if pe > 0 or ye > 0 else "none"
            hp = "held (sigma 0)" if held else "fitted (default)"
            print(f"| {boards} | {inp} | {nz} | {pl} | {hp} | {w['height'] * 1000:.1f} mm | {w['tilt']:.3f} deg | "
                  f"{w['yaw']:.3f} deg | {w['sigma_h'] * 1000:.1f} mm, {w['sigma_t']:.3f} deg |")


if __name__ == "__main__":
    main()
