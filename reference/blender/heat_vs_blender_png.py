"""docs/bench/weights_vs_blender_cesiumman.png: CesiumMan's vertices with a pair over 0.15 against
Blender's bone heat, for rigkit's method before fa32c02 (heat_numpy.py's switches) and now.

    python heat_vs_blender_png.py heat_weights.json ../../docs/bench/weights_vs_blender_cesiumman.png

Vertices 182 and 250 are the two the test finds over 0.15 (crates/rigkit/tests/heat_vs_blender.rs).
"""
import json, sys, numpy as np
sys.path.insert(0, __import__('os').path.dirname(__file__)); from heat_numpy import *
import matplotlib; matplotlib.use('Agg'); import matplotlib.pyplot as plt
d = json.load(open(sys.argv[1]))
c = next(c for c in d['cases'] if c['name'] == 'CesiumMan')
V = np.array(c['positions']); V[:, 1] = -V[:, 1]; Bn = norm(blender_weights(c))
old = dict(cull=False, unit_normals=False, clamp=True, edgecount=False, skip_adjacent=True)
W, Wp, info = heat(c, **old)
dn = np.abs(norm(Wp) - Bn); over_old = (dn > 0.15).any(1)
print('old method on welded CesiumMan: over', over_old.sum(), 'max %.3f mean %.4f' % (dn.max(), dn.mean()))
now = np.zeros(len(V), bool); now[[182, 250]] = True
ext = V.max(0) - V.min(0); ax = np.argsort(-ext)  # up axis, width axis, depth axis
up, wide, deep = ax[0], ax[1], ax[2]
fig, axs = plt.subplots(1, 3, figsize=(12, 6))
for k, (a, title) in enumerate([(axs[0], 'front'), (axs[1], 'side')]):
    h = wide if k == 0 else deep
    a.scatter(V[:, h], V[:, up], s=1, c='#bbbbbb')
    a.scatter(V[over_old, h], V[over_old, up], s=6, c='red', label=f'before: {over_old.sum()} vertices with a pair > 0.15')
    a.scatter(V[now, h], V[now, up], s=60, facecolors='none', edgecolors='blue', label='now: 2 vertices (182, 250)')
    a.set_aspect('equal'); a.set_title(f'CesiumMan, {title}')
axs[0].legend(loc='lower left', fontsize=8)
h = np.histogram
axs[2].hist(dn.max(1)[dn.max(1) > 0.01], bins=40, color='red', alpha=0.6, label='before (rigkit before fa32c02)')
W2, Wp2, _ = heat(c)
dn2 = np.abs(norm(Wp2) - Bn)
axs[2].hist(dn2.max(1)[dn2.max(1) > 0.01], bins=40, color='blue', alpha=0.5, label='now (Blender method)')
axs[2].set_title('vs Blender 5.0.1 bone heat')
axs[2].axvline(0.15, color='k'); axs[2].set_yscale('log'); axs[2].set_xlabel('largest |w_rigkit - w_Blender| per vertex'); axs[2].legend(fontsize=8)
plt.tight_layout(); plt.savefig(sys.argv[2], dpi=80)
