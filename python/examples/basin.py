"""A basin map of the forced system: the attractor each start (x0, x'0)
reaches, coloured by label, with the basin fractions and entropy.
Run: python basin.py [f] [n] (writes basin.png)."""

import sys

import matplotlib.pyplot as plt

import sdsweep

f = float(sys.argv[1]) if len(sys.argv) > 1 else 0.3
n = int(sys.argv[2]) if len(sys.argv) > 2 else 120
b = sdsweep.basin(sdsweep.linspace(-1.5, 1.5, n), sdsweep.linspace(-1, 1, n), f=f,
                  transient=200, samples=64, progress=True)
fig, ax = plt.subplots(figsize=(7, 6))
im = ax.pcolormesh(b.x, b.y, b.labels, cmap="tab10", vmin=-2, vmax=7, shading="nearest")
ax.set(xlabel="x0", ylabel="x'0",
       title=f"basins at f = {f}: entropy {b.metrics['basin_entropy']:.3f}")
for a in b.attractors:
    print(f"label {a['label']:2d}: {a['fraction']:.3f}  {a['name']}")
fig.colorbar(im, ax=ax, label="attractor label")
fig.savefig("basin.png", dpi=120)
print("wrote basin.png:", b)
