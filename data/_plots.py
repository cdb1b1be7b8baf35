"""Plots of a recording: time histories and spectra with the gear-set lines.

The lines marked come from the recording's labels (``mesh_hz``,
``carrier_hz``, ``planet_<set>_hz``: written by the simulator, or given for
a foreign recording).  Spectra are single-sided amplitude spectra with a
Hann window scaled by its coherent gain, so a tone ``A cos(2 pi f t)`` on a
bin reads ``A`` (Harris 1978, "On the use of windows for harmonic analysis
with the discrete Fourier transform", Proc. IEEE 66:51).
"""
from __future__ import annotations

import numpy as np

from planetvib._signal import amplitude_spectrum


def plot_recording(rec, *, path=None, revs: float = 2.0, max_hz: float | None = None):
    """Time histories (left) and amplitude spectra (right) of every channel.

    Parameters
    ----------
    rec : Recording
    path : str or Path, optional
        PNG to write (through a temporary name).
    revs : float
        Carrier revolutions shown in the time histories when the carrier
        frequency is known, else the first 0.1 s.
    max_hz : float, optional
        Upper end of the spectra; default 8.5 mesh harmonics or Nyquist.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    A recording with its mesh and carrier frequencies in the labels (as the
    simulator writes them); ``path="run.png"`` would also write the figure:

    >>> from planetvib.data import Recording
    >>> t = np.arange(2048) / 2048.0
    >>> x = np.sin(2 * np.pi * 200 * t) + 0.1 * np.sin(2 * np.pi * 180 * t)
    >>> rec = Recording(path="run.mcap", sample_rate=2048.0, channels=["ring2.ax"], units=["m/s^2"],
    ...                 samples=x[:, None], labels={"mesh_hz": 200.0, "carrier_hz": 20.0})
    >>> fig = plot_recording(rec, revs=2)
    >>> [ax.get_title() for ax in fig.axes]
    ['time history (100 ms, 2 carrier revs)', 'amplitude spectrum (Hann, peak)']
    >>> [text.get_text() for text in fig.axes[1].get_legend().get_texts()]
    ['mesh harmonics', '±k carrier']
    >>> import matplotlib.pyplot as plt
    >>> plt.close(fig)
    """
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    lab = rec.labels or {}
    fs = rec.sample_rate
    mesh = lab.get("mesh_hz")
    carrier = lab.get("carrier_hz")
    planets = {k[len("planet_"):-3]: v for k, v in lab.items()
               if k.startswith("planet_") and k.endswith("_hz") and k != "planet_pass_hz" and isinstance(v, float)}
    t_show = revs / carrier if carrier else 0.1
    n_show = min(rec.n_samples, max(16, int(round(t_show * fs))))
    nch = len(rec.channels)
    fig, axes = plt.subplots(nch, 2, figsize=(12, 2.6 * nch), squeeze=False)
    t = np.arange(n_show) / fs
    top = max_hz or (min(8.5 * mesh, fs / 2) if mesh else fs / 2)
    for i, (name, unit) in enumerate(zip(rec.channels, rec.units)):
        x = rec.samples[:, i]
        ax = axes[i, 0]
        ax.plot(t * 1e3, x[:n_show], lw=0.6)
        ax.set_ylabel(f"{name}\n[{unit}]", fontsize=8)
        ax.grid(alpha=0.3)
        f, a = amplitude_spectrum(x, sample_rate=fs)
        ax = axes[i, 1]
        keep = f <= top
        ax.semilogy(f[keep], np.maximum(a[keep], 1e-12 * max(a.max(), 1e-300)), lw=0.6, color="k")
        ax.grid(alpha=0.3, which="both")
        if mesh:
            for h in range(1, int(top // mesh) + 1):
                ax.axvline(h * mesh, color="tab:red", lw=0.8, alpha=0.8,
                           label="mesh harmonics" if h == 1 else None)
                for k in (1, 2):
                    if carrier:
                        for sgn in (-1, 1):
                            ax.axvline(h * mesh + sgn * k * carrier, color="tab:blue", lw=0.5, ls="--", alpha=0.6,
                                       label="±k carrier" if (h, k, sgn) == (1, 1, -1) else None)
                    for j, (pname, fp) in enumerate(planets.items()):
                        for sgn in (-1, 1):
                            ax.axvline(h * mesh + sgn * k * fp, color=f"C{2 + j}", lw=0.5, ls=":", alpha=0.8,
                                       label=f"±k planet {pname} rotation" if (h, k, sgn) == (1, 1, -1) else None)
        for j, (pname, fp) in enumerate(planets.items()):
            ax.axvline(fp, color=f"C{2 + j}", lw=0.8, ls=":")
        if i == 0 and (mesh or planets):
            ax.legend(fontsize=6, loc="upper right")
    axes[-1, 0].set_xlabel("time (ms)")
    axes[-1, 1].set_xlabel("frequency (Hz)")
    axes[0, 0].set_title(f"time history ({t_show * 1e3:.0f} ms" + (f", {revs:g} carrier revs)" if carrier else ")"),
                         fontsize=9)
    axes[0, 1].set_title("amplitude spectrum (Hann, peak)", fontsize=9)
    title = str(rec.path.name if hasattr(rec.path, "name") else rec.path)
    if "eccentricity_um" in lab:
        title += f"  eccentricity {lab['eccentricity_um']:g} µm, {lab.get('speed_rad_s', float('nan')):g} rad/s"
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    if path is not None:
        from planetvib._io import save_figure
        save_figure(fig, path)
    return fig
