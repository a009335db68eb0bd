# SPDX-License-Identifier: GPL-3.0-or-later
"""bench/run's pictures with matplotlib's mplot3d: input points, points coloured by segment,
feature curves, meshes (Lambert-shaded Poly3DCollection), side by side in one PNG per part."""
import numpy as np

import plyio

MAX_POINTS = 12000     # scatter panels: random subsample (fixed seed)
MAX_FACES = 120000     # meshes above this are drawn from a random face subset (holes show; noted in the title)


def _axes_setup(ax, lo, hi, title, elev, azim):
    c, r = (lo + hi) / 2, (hi - lo).max() / 2
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_box_aspect((1, 1, 1), zoom=1.35)
    ax.view_init(elev=elev, azim=azim)
    ax.set_axis_off()
    ax.set_title(title, fontsize=9)


def _subsample(n, m, seed=1):
    if n <= m:
        return np.arange(n)
    return np.sort(np.random.default_rng(seed).choice(n, m, replace=False))


def _towards_camera(elev, azim):
    e, a = np.radians(elev), np.radians(azim)
    return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def _light(elev, azim):
    # Light from near the viewer, raised a little and to the left, so faces facing the camera are bright.
    return _towards_camera(elev + 20, azim - 30)


def _mesh(ax, path, base, elev, azim):
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    ply = plyio.read_ply(path)
    v, f = plyio.positions(ply), ply["face"]
    note = ""
    if f is None or len(f) == 0:
        return "no faces"
    if len(f) > MAX_FACES:
        f = f[_subsample(len(f), MAX_FACES)]
        note = f", {MAX_FACES // 1000}k of {len(ply['face']) // 1000}k faces"
    tri = v[f]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    # Back-face culling (the meshes are closed and outward): mplot3d sorts polygons by mean depth
    # only, so without it back faces of large triangles show through.
    front = n @ _towards_camera(elev, azim) > 0
    tri, n = tri[front], n[front]
    shade = 0.25 + 0.75 * np.clip(n @ _light(elev, azim), 0, 1)
    colors = np.clip(np.outer(shade, base), 0, 1)
    # Not antialiased, and edges in the face colour: sub-pixel triangles drawn antialiased leave
    # seams through which the faces behind show.
    pc = Poly3DCollection(tri, facecolors=colors, edgecolors=colors, linewidths=0.3, antialiased=False)
    ax.add_collection3d(pc)
    return f"{len(ply['face']) // 1000}k faces{note}"


def render(out_png, title, panels, elev=25, azim=-55):
    """panels: list of (kind, path, label) with kind in points | segments | features | mesh; for
    features, path = (features.ply, points.ply) so the curves sit in faint context points."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    # Common frame: the bbox of the first panel's points.
    first = panels[0][1] if isinstance(panels[0][1], str) else panels[0][1][1]
    p0 = plyio.positions(plyio.read_ply(first))
    lo, hi = p0.min(0), p0.max(0)
    fig = plt.figure(figsize=(3.3 * len(panels), 3.6))
    for k, (kind, path, label) in enumerate(panels):
        ax = fig.add_subplot(1, len(panels), k + 1, projection="3d")
        sub = label
        try:
            if kind == "points":
                p = plyio.positions(plyio.read_ply(path))
                idx = _subsample(len(p), MAX_POINTS)
                ax.scatter(p[idx, 0], p[idx, 1], p[idx, 2], s=0.4, c="#3060a0", linewidths=0, depthshade=True)
                sub += f" ({len(p) // 1000}k pts)" if len(p) >= 1000 else f" ({len(p)} pts)"
            elif kind == "segments":
                ply = plyio.read_ply(path)
                p = plyio.positions(ply)
                seg = np.asarray(ply["vertex"].get("segment", np.full(len(p), -1)))
                idx = _subsample(len(p), MAX_POINTS)
                if "nx" in ply["vertex"]:  # oriented normals: hide the far side, as on a surface
                    nrm = np.stack([ply["vertex"][c] for c in ("nx", "ny", "nz")], 1)[idx]
                    idx = idx[nrm @ _towards_camera(elev, azim) > -0.1]
                cmap = plt.get_cmap("tab10")  # distinct colours for neighbouring ids; -1 (unassigned) grey
                col = np.where((seg[idx] >= 0)[:, None], cmap(seg[idx] % 10), (0.7, 0.7, 0.7, 1.0))
                ax.scatter(p[idx, 0], p[idx, 1], p[idx, 2], s=0.6, c=col, linewidths=0, depthshade=False)
                sub += f" ({len(set(seg[seg >= 0].tolist()))} segments)"
            elif kind == "features":
                from mpl_toolkits.mplot3d.art3d import Line3DCollection
                fpath, ppath = path
                ctx = plyio.positions(plyio.read_ply(ppath))
                idx = _subsample(len(ctx), MAX_POINTS // 2)
                ax.scatter(ctx[idx, 0], ctx[idx, 1], ctx[idx, 2], s=0.2, c="#b0b0b0", alpha=0.3, linewidths=0)
                ply = plyio.read_ply(fpath)
                fp = plyio.positions(ply)
                e = ply["edge"] if ply["edge"] is not None else np.zeros((0, 2), dtype=np.int64)
                ax.add_collection3d(Line3DCollection(fp[e], colors="#d02020", linewidths=1.2))
                sub += f" ({len(e)} edges)"
            elif kind == "mesh":
                base = np.array([0.55, 0.70, 0.90]) if "ours" in label else np.array([0.85, 0.75, 0.55])
                sub += f" ({_mesh(ax, path, base, elev, azim)})"
        except (OSError, ValueError, KeyError) as err:
            sub += f" (unreadable: {err})"
        _axes_setup(ax, lo, hi, sub, elev, azim)
    fig.suptitle(title, fontsize=11)
    fig.subplots_adjust(left=0, right=1, bottom=0, top=0.86, wspace=0)
    fig.savefig(out_png, dpi=100)
    plt.close(fig)
