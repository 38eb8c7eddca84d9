"""A numpy copy of Blender 5.0.1's bone heat (editors/armature/meshlaplacian.cc, read and rewritten),
with switches that put back, one at a time, what rigkit did differently before fa32c02:

    python heat_numpy.py heat_weights.json CesiumMan,humanoid "[{}, dict(cull=False)]"

prints, per case and switch set, the mean and max |w - w_Blender| (both pruned at 0.05 and
normalised per vertex) and how many vertices have a pair over 0.15. Switches: unit_normals
(vertex normal = normalised sum of unit face normals), cull (only triangles facing the vertex
block its ray), clamp (negative cotangent weights set to 0), edgecount (cot / triangles on the
edge, else / 2), skip_adjacent (the vertex's own triangles never block). Needs numpy and scipy.
"""
import json, sys
import numpy as np, scipy.sparse as sp, scipy.sparse.linalg as sla

def closest_seg(P, a, b):
    ab = b - a; l2 = ab @ ab
    t = np.clip(((P - a) @ ab) / l2, 0, 1) if l2 > 0 else np.zeros(len(P))
    return a + t[:, None] * ab

def ray_blocked(starts, vecs, dists, V, T, cull, skip=None):
    # watertight-ish Moller-Trumbore in float64
    A = V[T[:, 0]]; B = V[T[:, 1]]; C = V[T[:, 2]]
    e1 = B - A; e2 = C - A
    n = np.cross(e1, e2); nn = np.linalg.norm(n, axis=1); nn[nn == 0] = 1; n = n / nn[:, None]
    out = np.zeros(len(starts), bool)
    for s in range(0, len(starts), 32):
        o = starts[s:s+32, None, :]; d = vecs[s:s+32, None, :]
        p = np.cross(d, e2[None]); det = np.einsum('ijk,jk->ij', p, e1)
        with np.errstate(all='ignore'):
            inv = 1 / det
            S = o - A[None]
            u = np.einsum('ijk,ijk->ij', S, p) * inv
            q = np.cross(S, e1[None])
            v = np.einsum('ijk,ijk->ij', d, q) * inv
            t = np.einsum('jk,ijk->ij', e2, q) * inv
        hit = (np.abs(det) > 1e-12) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0) & (t < dists[s:s+32, None])
        if cull:
            hit &= np.einsum('jk,ijk->ij', n, np.broadcast_to(d, (d.shape[0], len(T), 3))) < -1e-5
        if skip is not None:
            sk = skip[s:s+32]
            hit &= ~((T[None, :, 0] == sk[:, None]) | (T[None, :, 1] == sk[:, None]) | (T[None, :, 2] == sk[:, None]))
        out[s:s+32] = hit.any(1)
    return out

_CACHE = {}
def heat(case, unit_normals=True, cull=True, clamp=False, edgecount=True, skip_adjacent=False, prune=0.05, edit=None):
    V = np.array(case['positions'], float); T = np.array(case['triangles'])
    bones = case['bones']; nb = len(bones); nv = len(V)
    H0 = np.array([b['head'] for b in bones], float); T0 = np.array([b['tail'] for b in bones], float)
    A = V[T[:, 0]]; B = V[T[:, 1]]; C = V[T[:, 2]]
    fn = np.cross(B - A, C - A)
    vn = np.zeros_like(V)
    fu = fn / np.maximum(np.linalg.norm(fn, axis=1), 1e-30)[:, None] if unit_normals else fn
    for k in range(3): np.add.at(vn, T[:, k], fu)
    vn /= np.maximum(np.linalg.norm(vn, axis=1), 1e-30)[:, None]
    # distances
    D = np.zeros((nv, nb)); Q = np.zeros((nv, nb, 3))
    for j in range(nb):
        q = closest_seg(V, H0[j], T0[j]); Q[:, j] = q
        d = V - q; dist = np.linalg.norm(d, axis=1)
        cos = np.einsum('ij,ij->i', d / np.maximum(dist, 1e-30)[:, None], vn)
        D[:, j] = dist / (0.5 * (cos + 1.001))
    mind = D.min(1)
    close = D <= mind[:, None] * (1 + 1e-4)
    vi, bj = np.nonzero(close)
    start = V[vi]; vec = Q[vi, bj] - start
    start = start + vec * 1e-5; vec = vec * (1 - 2e-5)
    dist = np.linalg.norm(vec, axis=1); vecn = vec / np.maximum(dist, 1e-30)[:, None]
    key = (id(case), cull, skip_adjacent, unit_normals)
    if key not in _CACHE: _CACHE[key] = ray_blocked(start, vecn, dist, V, T, cull, vi if skip_adjacent else None)
    blocked = _CACHE[key]
    vis = np.zeros((nv, nb), bool); vis[vi[~blocked], bj[~blocked]] = True
    if edit is not None: edit(vis, D)
    num = vis.sum(1)
    Hh = np.where(num > 0, num / np.maximum(mind, 1e-4) ** 2, 0)
    # laplacian
    def cot(a, b, c):
        x = b - a; y = c - a; cr = np.linalg.norm(np.cross(x, y), axis=1)
        return np.where(cr > 1.1920929e-7, np.einsum('ij,ij->i', x, y) / np.where(cr > 0, cr, 1), 0)
    c1 = cot(A, B, C); c2 = cot(B, C, A); c3 = cot(C, A, B)
    # areas (Blender: 2x mixed)
    def ang(a, b, c):
        x = b - a; y = c - a
        return np.arccos(np.clip(np.einsum('ij,ij->i', x, y) / np.linalg.norm(x, axis=1) / np.linalg.norm(y, axis=1), -1, 1))
    ob1 = ang(A, B, C) > np.pi / 2; ob2 = (~ob1) & (ang(B, C, A) > np.pi / 2); ob3 = (~ob1) & (~ob2) & (ang(C, A, B) > np.pi / 2)
    ob = ob1 | ob2 | ob3
    area = 0.5 * np.linalg.norm(fn, axis=1)
    l1 = np.sum((B - C) ** 2, 1); l2 = np.sum((A - C) ** 2, 1); l3 = np.sum((A - B) ** 2, 1)
    t1 = c1 * l1; t2 = c2 * l2; t3 = c3 * l3
    va = np.zeros(nv)
    np.add.at(va, T[:, 0], np.where(ob, np.where(ob1, area, area * 0.5), (t2 + t3) * 0.25))
    np.add.at(va, T[:, 1], np.where(ob, np.where(ob2, area, area * 0.5), (t1 + t3) * 0.25))
    np.add.at(va, T[:, 2], np.where(ob, np.where(ob3, area, area * 0.5), (t1 + t2) * 0.25))
    # edge counts
    E = np.concatenate([T[:, [1, 2]], T[:, [2, 0]], T[:, [0, 1]]]); E.sort(1)
    key = E[:, 0] * nv + E[:, 1]
    uk, inv, cnt = np.unique(key, return_inverse=True, return_counts=True)
    ec = cnt[inv]
    cw = np.concatenate([c1, c2, c3]) / (ec if edgecount else 2.0)
    # sum per edge
    wsum = np.bincount(inv, cw)
    if clamp: wsum = np.maximum(wsum, 0)
    ei = uk // nv; ej = uk % nv
    L = sp.coo_matrix((np.concatenate([-wsum, -wsum]), (np.concatenate([ei, ej]), np.concatenate([ej, ei]))), shape=(nv, nv)).tocsr()
    L = L - sp.diags(np.asarray(L.sum(1)).ravel())
    scale = np.where(va != 0, 0.5 / np.where(va != 0, va, 1), 0)
    M = sp.diags(scale) @ L + sp.diags(Hh)
    try:
        lu = sla.splu(M.tocsc())
    except RuntimeError:
        M = M + sp.identity(nv) * 1e-9; lu = sla.splu(M.tocsc())
    W = np.zeros((nv, nb))
    for j in range(nb):
        rhs = np.where(vis[:, j], Hh / np.maximum(num, 1), 0)
        W[:, j] = lu.solve(rhs)
    info = dict(num=num, vis=vis, D=D, H=Hh)
    Wp = np.where(W > prune, W, 0)
    return W, Wp, info

def blender_weights(case):
    nv = len(case['positions']); nb = len(case['bones'])
    W = np.zeros((nv, nb))
    for v, j, w in case['weights']: W[v, j] += w
    return W

def norm(W):
    s = W.sum(1, keepdims=True); return np.where(s > 0, W / np.where(s > 0, s, 1), 0)

if __name__ == '__main__':
    d = json.load(open(sys.argv[1])); names = sys.argv[2].split(',')
    configs = eval(sys.argv[3]) if len(sys.argv) > 3 else [{}]
    for c in d['cases']:
        if c['name'] not in names: continue
        Bw = blender_weights(c); Bn = norm(Bw)
        for cfg in configs:
            W, Wp, info = heat(c, **cfg)
            diffraw = np.abs(np.where(W > 0.05, W, 0) - Bw)  # unnormalised vs Blender's stored
            dn = np.abs(norm(Wp) - Bn)
            over = (dn > 0.15).any(1).sum()
            print(c['name'], cfg, f"raw max {diffraw.max():.4g} mean {diffraw.mean():.3g} | norm mean {dn.mean():.4f} max {dn.max():.3f} over {over}", flush=True)
