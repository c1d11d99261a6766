# %% [markdown]
# # geardyn from Python: the paper's Fig. 3 and a speed sweep into a DataFrame
#
# Run it as a script (`python examples/python/paper_and_sweep.py [OUT_DIR]`) or cell by cell in
# an editor that knows `# %%` cells (VS Code, Spyder, Jupytext). Needs `pip install ./python`;
# the figures need matplotlib and the table pandas (both optional).

# %%
import pathlib
import sys

import numpy as np

import geardyn

ROOT = pathlib.Path(__file__).resolve().parents[2]
OUT = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "examples" / "python" / "out"
OUT.mkdir(parents=True, exist_ok=True)

case = geardyn.load_case(ROOT / "cases" / "paper.toml")
print(case)  # Case("…/cases/paper.toml", format="pair", … keys set)

# %% [markdown]
# ## Fig. 3: the DTE for pinion mass eccentricities ρ1 = 0, 1 and 3 mm
# One run per level; `result["dte"]` is the dynamic transmission error [m] on the output grid
# `result.t` [s]. The window is one pinion revolution after the transient.

# %%
rpm = case["load.input_speed_rpm"]
revolution = 60.0 / rpm
runs = {
    rho: geardyn.run(case, **{"pinion.eccentricity": rho, "simulation.duration": revolution})
    for rho in (0.0, 1e-3, 3e-3)
}
for rho, r in runs.items():
    d = r.summary["dte"]
    regime = r.summary["steady_state"]["contact"]["regime"]
    print(f"ρ1 = {rho * 1e3:.0f} mm: DTE {d['min'] * 1e6:.3f} … {d['max'] * 1e6:.3f} µm ({regime})")

# %%
try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    plt = None
    print("matplotlib is not installed: no figures")

if plt is not None:
    fig, (full, zoom) = plt.subplots(2, 1, figsize=(8, 6.4), layout="constrained")
    z = case["pinion.teeth"]
    tm = revolution / z  # mesh period [s]
    for rho, r in runs.items():
        label = f"ρ1 = {rho * 1e3:.0f} mm"
        full.plot(r.t, r["dte"] * 1e6, lw=0.8, label=label)
        keep = r.t >= r.t[-1] - 3 * tm
        zoom.plot(r.t[keep], r["dte"][keep] * 1e6, lw=1.2, label=label)
    full.set(title=f"DTE over one pinion revolution ({rpm:.0f} rpm)", xlabel="time [s]",
             ylabel="DTE δ [µm]")
    zoom.set(title="last three mesh periods", xlabel="time [s]", ylabel="DTE δ [µm]")
    fig.legend(*full.get_legend_handles_labels(), loc="outside lower center", ncols=3)
    fig.savefig(OUT / "python_fig3.png", dpi=110)

# %% [markdown]
# ## A speed sweep, up and down, into a DataFrame
# Continuation up and then down the speed range carries each point's state into the next, so
# the two branches of the backlash nonlinearity's jump show as hysteresis near the primary mesh
# resonance (the linear pair's 10.6 kHz mesh mode, bent to lower speeds by the separating teeth). The points run in
# parallel (one chain per direction), with the GIL released.

# %%
speeds = np.linspace(16000.0, 30000.0, 57)
s = geardyn.sweep(case, "load.input_speed_rpm", speeds, direction="both", mesh_periods=200,
                  transient_periods=100)
print(s)
try:
    df = s.to_pandas()
    print(df[["direction", "load.input_speed_rpm", "dte_p2p", "regime"]].head(8))
except ImportError:
    df = None
    print("pandas is not installed: the table stays as NumPy arrays in s.points")

# %%
if plt is not None:
    fig, ax = plt.subplots(figsize=(8, 4), layout="constrained")
    directions = np.array(s["direction"])
    for d, marker in (("up", "^"), ("down", "v")):
        on = directions == d
        ax.plot(s["load.input_speed_rpm"][on], s["dte_p2p"][on] * 1e6, marker=marker, ms=4,
                lw=1, label=f"sweep {d}")
    ax.set(title="DTE peak-to-peak against speed (continuation up and down)",
           xlabel="input speed ω1 [rpm]", ylabel="DTE p2p [µm]")
    ax.legend()
    fig.savefig(OUT / "python_sweep.png", dpi=110)
    print(f"figures in {OUT}")
