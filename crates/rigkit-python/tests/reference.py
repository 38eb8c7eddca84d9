"""numpy reference implementations, written independently of rigkit's Rust code."""

import numpy as np


def quat_to_matrix(q):
    """(N,4) xyzw unit quaternions -> (N,3,3) rotation matrices."""
    x, y, z, w = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def matrix_to_quat(m):
    """(N,3,3) rotations -> (N,4) xyzw (Shepperd's method)."""
    out = np.zeros((len(m), 4))
    for i, r in enumerate(m):
        t = np.trace(r)
        if t > 0:
            s = 2 * np.sqrt(t + 1)
            out[i] = [(r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, s / 4]
        else:
            k = int(np.argmax(np.diag(r)))
            a, b = (k + 1) % 3, (k + 2) % 3
            s = 2 * np.sqrt(1 + r[k, k] - r[a, a] - r[b, b])
            q = np.zeros(4)
            q[k] = s / 4
            q[a] = (r[a, k] + r[k, a]) / s
            q[b] = (r[b, k] + r[k, b]) / s
            q[3] = (r[b, a] - r[a, b]) / s
            out[i] = q
    return out


def trs_matrices(t, q, s):
    """Local TRS -> (N,4,4) matrices T * R * S."""
    n = len(t)
    m = np.zeros((n, 4, 4))
    m[:, :3, :3] = quat_to_matrix(q) * s[:, None, :]
    m[:, :3, 3] = t
    m[:, 3, 3] = 1
    return m


def fk(parents, local):
    """Model matrices from local matrices, parents before children."""
    model = np.zeros_like(local)
    for i, p in enumerate(parents):
        model[i] = local[i] if p < 0 else model[p] @ local[i]
    return model


def normalised(weights):
    return weights / weights.sum(axis=1, keepdims=True)


def lbs(palette, joints, weights, positions):
    w = normalised(weights.astype(np.float64))
    blended = np.einsum("vk,vkij->vij", w, palette[joints].astype(np.float64))
    p = np.concatenate([positions, np.ones((len(positions), 1))], 1)
    return np.einsum("vij,vj->vi", blended, p)[:, :3]


def rigid(palette, joints, weights, positions):
    k = np.argmax(weights, axis=1)
    j = joints[np.arange(len(joints)), k]
    p = np.concatenate([positions, np.ones((len(positions), 1))], 1)
    return np.einsum("vij,vj->vi", palette[j].astype(np.float64), p)[:, :3]


def quat_mul(a, b):
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        -1,
    )


def dqs(palette, joints, weights, positions):
    """Dual quaternion skinning of rigid palettes, Blender's hemisphere rule (flip against the running sum)."""
    rot = matrix_to_quat(palette[:, :3, :3].astype(np.float64))
    t = palette[:, :3, 3].astype(np.float64)
    tq = np.concatenate([t, np.zeros((len(t), 1))], 1)
    dual = 0.5 * quat_mul(tq, rot)
    w = normalised(weights.astype(np.float64))
    out = np.zeros((len(positions), 3))
    for v in range(len(positions)):
        r_sum = np.zeros(4)
        d_sum = np.zeros(4)
        for k in range(joints.shape[1]):
            j, wk = joints[v, k], w[v, k]
            if wk == 0:
                continue
            if np.dot(r_sum, rot[j]) < 0:
                wk = -wk
            r_sum += wk * rot[j]
            d_sum += wk * dual[j]
        n = np.linalg.norm(r_sum)
        r, d = r_sum / n, d_sum / n
        conj = r * np.array([-1, -1, -1, 1])
        trans = 2 * quat_mul(d, conj)[:3]
        out[v] = quat_to_matrix(r[None])[0] @ positions[v] + trans
    return out


def random_rigid_palette(rng, n):
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    m = np.zeros((n, 4, 4))
    m[:, :3, :3] = quat_to_matrix(q)
    m[:, :3, 3] = rng.normal(size=(n, 3))
    m[:, 3, 3] = 1
    return m.astype(np.float32)
