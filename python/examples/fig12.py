"""The paper's Fig. 12: the bifurcation diagram over the forcing amplitude f
(x at the Poincaré instants), drawn from a density grid counted on the
engine. Run: python fig12.py [lanes] (writes fig12.png)."""

import sys

import matplotlib.pyplot as plt
import numpy as np

import sdsweep

lanes = int(sys.argv[1]) if len(sys.argv) > 1 else 1400
r = sdsweep.bifurcation("f", sdsweep.linspace(0, 1.4, lanes), transient=300, samples=100,
                        keep_samples=False, summary=True, density=(min(lanes, 1400), 800),
                        x_range=(-2, 2), progress=True)
grid = r.density().astype(float)
fig, ax = plt.subplots(figsize=(10, 6))
ax.imshow(np.log1p(grid), origin="lower", aspect="auto", cmap="Greys", vmax=2,
          extent=(*r.density_param_range, *r.density_x_range))
ax.set(xlabel="f", ylabel="x (Poincaré section)", title=f"Fig. 12 on {r.engine['adapter']}")
for f, y in [(0.06, 1.7), (0.35, 1.7), (0.372, 1.85)]:
    i = np.argmin(abs(r.values - f))
    ax.annotate(f"P{int(r.summary['period'][i])}", (f, y), ha="center", color="tab:red")
fig.savefig("fig12.png", dpi=120)
print("wrote fig12.png:", r)
