"""Plots of the system model (matplotlib, Agg backend, files only)."""
from __future__ import annotations

import numpy as np

from planetvib._io import save_figure


def plot_mesh_stiffness(system, *, path=None, ax=None):
    """Mesh stiffness of every mesh over one mesh period, one panel per mesh
    kind, each planet's curve shifted by its mesh phase (so the phasing
    between planets is visible).

    Parameters
    ----------
    system : System
    path : str or Path, optional
        Write the figure there (PNG) when given.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    One panel per mesh kind (``path="mesh_stiffness.png"`` also writes it):

    >>> from planetvib.sim import load_preset, plot_mesh_stiffness
    >>> fig = plot_mesh_stiffness(load_preset("single_stage"))
    >>> [ax.get_title() for ax in fig.axes]
    ['sun-planet: planet/sun', 'ring-planet: planet/ring']
    >>> [len(ax.get_lines()) for ax in fig.axes]             # a curve per planet
    [3, 3]
    >>> import matplotlib.pyplot as plt
    >>> plt.close(fig)
    """
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    groups: dict[str, list] = {}
    for m in system.meshes:
        gname = f"{m.kind}: " + "/".join(sorted({system.bodies[m.a].gear.name, system.bodies[m.b].gear.name}))
        groups.setdefault(gname, []).append(m)
    fig, axes = plt.subplots(len(groups), 1, figsize=(7, 2.2 * len(groups)), sharex=True, squeeze=False)
    for axi, (gname, ms) in zip(axes[:, 0], groups.items()):
        for m in ms:
            k = np.asarray(m.stiffness)
            n = len(k)
            phase = np.arange(n) / n
            # stiffness seen at time t: k(phase0 + t / T_mesh)
            shifted = np.interp((phase + m.phase0) % 1.0, np.append(phase, 1.0), np.append(k, k[0]))
            axi.plot(phase, shifted / 1e8, label=m.name, lw=1.2)
        axi.set_title(gname, fontsize=9)
        axi.set_ylabel("k (1e8 N/m)")
        axi.grid(alpha=0.3)
        axi.legend(fontsize=7, ncol=3, loc="lower right")
    axes[-1, 0].set_xlabel("time / mesh period (t = 0 at the start of the run)")
    fig.suptitle(f"{system.name}: mesh stiffness over one mesh period", fontsize=10)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig
