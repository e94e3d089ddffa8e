#!/usr/bin/env python3
"""The README's quick start from Python, then a Hess chart of a right superior oblique palsy
drawn with matplotlib.

    PYTHONPATH=build/python /usr/bin/python3 examples/python_quickstart.py [OUT_DIR]

Writes OUT_DIR/hess_so_palsy.png (default: the current directory). Run from the repository
root. Every dict is the JSON the matching `strabo` command writes; time series are NumPy arrays.
"""
import os
import sys

import strabo

out_dir = sys.argv[1] if len(sys.argv) > 1 else "."
model = strabo.load_model("models/normal_idealized.urdf", eye="right")

# strabo fixate models/normal_idealized.urdf --gaze 20,10
fix = model.fixate(gaze=(20, 10), torsion="listing")
a = fix["achieved"]
print(f"fixate 20,10: achieved H {a['horizontal_deg']:.3f} V {a['vertical_deg']:.3f} "
      f"T {a['torsion_deg']:.3f} deg (Listing's false torsion), converged {fix['converged']}")
print("  innervation", {m: round(x, 4) for m, x in fix["innervation"].items()})
print("  LR force", fix["muscles"]["LR"]["force_gf"], "gf")

# strabo equilibrium --innervation LR=+0.1,MR=-0.03
eq = model.equilibrium(innervation={"LR": "+0.1", "MR": "-0.03"})
print(f"equilibrium LR+0.1 MR-0.03: H {eq['achieved']['horizontal_deg']:.2f} deg")

# strabo simulate with the README's step
traj = model.simulate(innervation={"t_s": [0, 0.01, 0.3], "a_LR": [0.0847, 0.3, 0.3], "a_MR": [0.0752, 0, 0]})
print(f"simulate step: {len(traj['t_s'])} samples, final H {traj['horizontal_deg'][-1]:.2f} deg")

# strabo saccade --from 0,0 --to 20,0
sac = model.saccade(start=(0, 0), end=(20, 0))
s = sac["summary"]
print(f"saccade 0 -> 20: peak {s['peak_velocity_dps']:.0f} deg/s (main sequence {s['desired_peak_velocity_dps']:.0f}), "
      f"duration {s['duration_s'] * 1000:.0f} ms")

# A right SO palsy (Model -> Model) and its Hess chart (strabo hess --palsy SO=0)
palsy = model.derive(palsy={"SO": 0})
chart = strabo.hess(palsy, eye="right", grid=(3, 3), range_deg=20, fixing="healthy")
centre = chart["points"][4]["deviation"]
print(f"right SO palsy, primary position: vertical {centre['vertical_pd']:+.2f} PD (right eye higher), "
      f"torsion {centre['torsion_deg']:+.2f} deg (excyclo)")

# The example checks its own results (exit 1 otherwise): the gaze is held, the saccade lands,
# and a right SO palsy gives a right hypertropia with excyclotorsion in primary position.
checks = {
    "fixate converged within 0.01 deg": fix["converged"] and abs(a["horizontal_deg"] - 20) < 0.01
    and abs(a["vertical_deg"] - 10) < 0.01,
    "saccade ends within 0.5 deg": abs(sac["horizontal_deg"][-1] - 20) < 0.5,
    "SO palsy: right hypertropia and excyclotorsion": centre["vertical_deg"] > 0 and centre["torsion_deg"] > 0,
}
for what, ok in checks.items():
    if not ok:
        print("FAILED:", what)
        sys.exit(1)

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed (Debian python3-matplotlib): no chart drawn")
    sys.exit(0)

pts = chart["points"]
n = 3
eye = pts[0]["non_fixing"]["eye"]
sign = 1 if eye == "right" else -1  # eye-relative horizontal (abduction +) to head-fixed right
at = [(sign * p["non_fixing"]["achieved"]["horizontal_deg"], p["non_fixing"]["achieved"]["vertical_deg"]) for p in pts]
tg = [(p["gaze"]["right_deg"], p["gaze"]["up_deg"]) for p in pts]
fig, ax = plt.subplots(figsize=(5, 5))
for r in range(n):
    row = [r * n + c for c in range(n)]
    col = [c * n + r for c in range(n)]
    for idx in (row, col):
        ax.plot([tg[i][0] for i in idx], [tg[i][1] for i in idx], ":", color="0.6")
        ax.plot([at[i][0] for i in idx], [at[i][1] for i in idx], "-o", color="C3", ms=4)
ax.set(xlim=(-32, 32), ylim=(-32, 32), aspect="equal", xlabel="right (deg)", ylabel="up (deg)",
       title=f"{eye} eye ({chart['fixing_eye']} eye fixing), right SO palsy")
ax.grid(alpha=0.3)
path = os.path.join(out_dir, "hess_so_palsy.png")
fig.savefig(path, dpi=100, bbox_inches="tight")
print("wrote", path)
