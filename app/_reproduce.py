"""The paper's numerical study, reproduced (its Section 4, Figs. 6-8).

Eccentricity 0 to 80 µm in 10 µm steps on all six planets with the paper's
directions (Fig. 5), at 121 and 378 rad/s input speed on ring gear 1; the
vibration of ring gear 2: angular acceleration about Z and translational
acceleration along X.  Noise-free, as the paper's simulations.

Outputs (all written atomically into one folder): ``statistics.csv``
(columns ``speed_rad_s, eccentricity_um, channel, rms, ptp``),
``fig6_time_<speed>.png`` (time histories, one panel per level),
``fig7_8_statistics.png`` (RMS and PTP against eccentricity at both speeds),
``spectra_<speed>.png`` (with the mesh frequency, its harmonics and the
carrier and planet-rotation sidebands marked), and ``report.md`` with a
table setting each of the paper's conclusions beside what planetvib finds.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planetvib import vocab
from planetvib._io import atomic_path, save_figure

LEVELS_UM = tuple(float(x) for x in range(0, 90, 10))
SPEEDS = (121.0, 378.0)
CHANNELS = ("ring2.alpha_z", "ring2.ax")
#: The unit of each channel, for the axes of the figures (sim/_sensor.py: SI).
CHANNEL_UNITS = {"ring2.alpha_z": "rad/s²", "ring2.ax": "m/s²"}


def _one(task):
    """Worker: one (speed, level) run -> statistics and a short excerpt."""
    preset, speed, ecc, duration, transient = task
    from planetvib.sim import Scenario, simulate
    sc = Scenario(preset=preset, speed_rad_s=speed, eccentricity_um=ecc, duration_s=duration,
                  transient_s=transient)
    res = simulate(sc, record_forces=True)
    out = {"speed": speed, "ecc": ecc, "labels": res.labels, "fs": res.sample_rate, "wall_s": res.raw.wall_s}
    for ch in CHANNELS:
        x = res.channel(ch)
        out[ch] = {"rms": float(np.sqrt(np.mean(x ** 2))), "ptp": float(np.ptp(x)), "signal": x.astype(np.float32)}
    f = res.raw.mesh_force
    out["contact_loss"] = float(np.mean(f[:, :, 0] == 0.0))
    out["back_contact"] = float(np.mean(f[:, :, 1] > 0.0))
    return out


@dataclass
class ReproduceResult:
    """What :func:`reproduce` wrote and found.

    Attributes
    ----------
    folder : Path
        The report's folder (``report.md``, ``statistics.csv``, the figures).
    rows : list of dict
        One row per run and channel: ``speed_rad_s``, ``eccentricity_um``,
        ``channel``, ``rms``, ``ptp`` (the channel's unit) and
        ``contact_loss_fraction``.
    findings : list of dict
        Each of the paper's conclusions tested: ``claim``, ``paper``,
        ``planetvib`` (the figure) and ``agrees``.
    wall_s : float
        Wall time of the study, s.

    Examples
    --------
    >>> r = ReproduceResult(folder=Path("paper"), rows=[], findings=[
    ...     {"claim": "PTP grows", "paper": "increases", "planetvib": "rho = +1.00", "agrees": True}],
    ...     wall_s=61.0)
    >>> sum(f["agrees"] for f in r.findings), len(r.findings)
    (1, 1)
    """

    folder: Path
    rows: list
    findings: list
    wall_s: float


def _spearman(x, y) -> float:
    from scipy.stats import spearmanr
    return float(spearmanr(x, y).statistic)


def reproduce(folder, *, quick: bool = False, jobs: int = 1, progress: bool = True,
              preset: str = vocab.DEFAULT_PRESET) -> ReproduceResult:
    """Run the study and write its report into ``folder``.

    Parameters
    ----------
    quick : bool
        0.25 s recorded per run after 0.1 s of transient (1 s after 0.2 s
        otherwise), for a report in a few minutes.
    jobs : int
        Local worker processes.
    preset : str
        The gear set; the paper's compound set (the vocabulary's default
        preset) unless told.

    Examples
    --------
    The study is 18 runs (121 and 378 rad/s, 0 to 80 µm in steps of 10); with
    ``quick`` it takes about a minute on two cores (``planetvib reproduce --quick``):

    >>> r = reproduce("paper", quick=True, jobs=2, progress=False)  # doctest: +SKIP
    >>> sorted(p.name for p in r.folder.iterdir())[:3]  # doctest: +SKIP
    ['fig6_time_121.png', 'fig6_time_378.png', 'fig7_8_statistics.png']
    >>> r.findings[0]["claim"], r.findings[0]["agrees"]  # doctest: +SKIP
    ('PTP of ring2.alpha_z grows with eccentricity at 121 rad/s (conclusion 1)', True)
    """
    import pandas as pd

    from planetvib._executor import TaskFailure, run_tasks
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    duration, transient = (0.25, 0.1) if quick else (1.0, 0.2)
    t0 = time.perf_counter()
    if jobs > 1:  # compile once in the parent, the workers load numba's cache
        _one((preset, SPEEDS[0], 0.0, 0.002, 0.0))
    tasks = [(preset, s, e, duration, transient) for s in SPEEDS for e in LEVELS_UM]
    results = {}
    for task, res in run_tasks(_one, tasks, jobs=jobs, progress=progress, desc="reproducing", unit="run"):
        if isinstance(res, TaskFailure):
            raise RuntimeError(f"run {task[1:3]} failed: {res.message}\n{res.traceback}")
        results[(res["speed"], res["ecc"])] = res
    rows = [{"speed_rad_s": s, "eccentricity_um": e, "channel": ch, "rms": results[(s, e)][ch]["rms"],
             "ptp": results[(s, e)][ch]["ptp"], "contact_loss_fraction": results[(s, e)]["contact_loss"]}
            for s in SPEEDS for e in LEVELS_UM for ch in CHANNELS]
    df = pd.DataFrame(rows)
    with atomic_path(folder / "statistics.csv") as tmp:
        df[["speed_rad_s", "eccentricity_um", "channel", "rms", "ptp"]].to_csv(tmp, index=False)
    findings = _findings(df)
    _figures(folder, results, df)
    _report(folder, df, findings, results, duration, transient, quick)
    return ReproduceResult(folder=folder, rows=rows, findings=findings, wall_s=time.perf_counter() - t0)


def _findings(df) -> list[dict]:
    """Each of the paper's conclusions, tested on planetvib's statistics."""
    out = []

    def series(speed, ch, stat):
        d = df[(df.speed_rad_s == speed) & (df.channel == ch)].sort_values("eccentricity_um")
        return d.eccentricity_um.to_numpy(), d[stat].to_numpy()

    for speed in SPEEDS:
        for ch in CHANNELS:
            e, p = series(speed, ch, "ptp")
            rho = _spearman(e, p)
            out.append({"claim": f"PTP of {ch} grows with eccentricity at {speed:g} rad/s (conclusion 1)",
                        "paper": "increases", "planetvib": f"Spearman rho = {rho:+.2f}; PTP {p[0]:.3g} -> {p[-1]:.3g}",
                        "agrees": bool(rho > 0.8)})
    for ch in CHANNELS:
        e, r = series(378.0, ch, "rms")
        rho = _spearman(e, r)
        out.append({"claim": f"RMS of {ch} grows with eccentricity at 378 rad/s (conclusion 2)",
                    "paper": "increases", "planetvib": f"Spearman rho = {rho:+.2f}; RMS {r[0]:.3g} -> {r[-1]:.3g}",
                    "agrees": bool(rho > 0.8)})
        e, r = series(121.0, ch, "rms")
        peak = float(e[int(np.argmax(r))])
        out.append({"claim": f"RMS of {ch} at 121 rad/s peaks between 50 and 60 µm, then falls (conclusion 2)",
                    "paper": "peak at 50-60 µm", "planetvib": f"maximum at {peak:g} µm (RMS {r.max():.3g})",
                    "agrees": bool(50.0 <= peak <= 60.0 and r[-1] < r.max())})
    for ch in CHANNELS:
        a = df[(df.speed_rad_s == 121.0) & (df.channel == ch)].rms.mean()
        b = df[(df.speed_rad_s == 378.0) & (df.channel == ch)].rms.mean()
        out.append({"claim": f"{ch} vibrates more at 121 than at 378 rad/s (Sec. 4)", "paper": "121 > 378",
                    "planetvib": f"mean RMS {a:.3g} at 121, {b:.3g} at 378", "agrees": bool(a > b)})
    return out


def _figures(folder: Path, results: dict, df) -> None:
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from planetvib._signal import amplitude_spectrum

    for speed in SPEEDS:
        fig, axes = plt.subplots(len(LEVELS_UM), 2, figsize=(11, 1.3 * len(LEVELS_UM)), sharex=True, squeeze=False)
        for i, e in enumerate(LEVELS_UM):
            r = results[(speed, e)]
            fs = r["fs"]
            n = min(len(r[CHANNELS[0]]["signal"]), int(round(2.0 / r["labels"]["carrier_hz"] * fs)))
            t = np.arange(n) / fs * 1e3
            for j, ch in enumerate(CHANNELS):
                ax = axes[i, j]
                ax.plot(t, r[ch]["signal"][:n], lw=0.4)
                ax.text(0.01, 0.8, f"{chr(97 + i)}) {e:g} µm", transform=ax.transAxes, fontsize=7)
                ax.tick_params(labelsize=6)
        axes[0, 0].set_title("ring 2 angular acceleration about Z (rad/s²)", fontsize=8)
        axes[0, 1].set_title("ring 2 acceleration along X (m/s²)", fontsize=8)
        axes[-1, 0].set_xlabel("time (ms), two carrier revolutions", fontsize=7)
        axes[-1, 1].set_xlabel("time (ms), two carrier revolutions", fontsize=7)
        fig.suptitle(f"As the paper's Fig. 6, input speed {speed:g} rad/s", fontsize=9)
        fig.tight_layout()
        save_figure(fig, folder / f"fig6_time_{speed:g}.png")
        plt.close(fig)

    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5))
    for j, ch in enumerate(CHANNELS):
        for i, stat in enumerate(("rms", "ptp")):
            ax = axes[i, j]
            for speed, mk in zip(SPEEDS, ("o-", "s--")):
                d = df[(df.speed_rad_s == speed) & (df.channel == ch)].sort_values("eccentricity_um")
                ax.plot(d.eccentricity_um, d[stat], mk, label=f"{speed:g} rad/s")
            ax.set_xlabel("eccentricity of every planet (µm)")
            ax.set_ylabel(f"{stat.upper()} of {ch} ({CHANNEL_UNITS[ch]})")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
    fig.suptitle("As the paper's Figs. 7 and 8: statistics of ring 2 against eccentricity", fontsize=10)
    fig.tight_layout()
    save_figure(fig, folder / "fig7_8_statistics.png")
    plt.close(fig)

    for speed in SPEEDS:
        fig, axes = plt.subplots(2, 1, figsize=(10, 6), squeeze=False)
        lab = results[(speed, 0.0)]["labels"]
        fm, fc = lab["mesh_hz"], lab["carrier_hz"]
        fps = {k[len("planet_"):-3]: v for k, v in lab.items()
               if k.startswith("planet_") and k.endswith("_hz") and k != "planet_pass_hz"}
        for j, ch in enumerate(CHANNELS):
            ax = axes[j, 0]
            for e, col in ((0.0, "0.6"), (40.0, "tab:blue"), (80.0, "tab:red")):
                f, a = amplitude_spectrum(results[(speed, e)][ch]["signal"], sample_rate=results[(speed, e)]["fs"])
                keep = f < 3.5 * fm
                ax.semilogy(f[keep], np.maximum(a[keep], 1e-9), lw=0.6, color=col, label=f"{e:g} µm")
            for h in (1, 2, 3):
                ax.axvline(h * fm, color="k", lw=0.8, alpha=0.7)
                for sgn in (-1, 1):
                    ax.axvline(h * fm + sgn * fc, color="tab:green", lw=0.5, ls="--")
                    for fp in fps.values():
                        ax.axvline(h * fm + sgn * fp, color="tab:purple", lw=0.5, ls=":")
            ax.set_ylabel(f"{ch} amplitude ({CHANNEL_UNITS[ch]}, peak)")
            ax.grid(alpha=0.3, which="both")
            ax.legend(fontsize=7, loc="upper right")
        axes[-1, 0].set_xlabel(f"frequency (Hz): mesh {fm:.1f} Hz (black), ± carrier {fc:.2f} Hz (green), "
                               "± planet rotation (purple)")
        fig.suptitle(f"Ring 2 spectra at {speed:g} rad/s", fontsize=10)
        fig.tight_layout()
        save_figure(fig, folder / f"spectra_{speed:g}.png")
        plt.close(fig)


def _report(folder, df, findings, results, duration, transient, quick) -> None:
    lab = results[(121.0, 0.0)]["labels"]
    lines = ["# The paper's numerical study, reproduced by planetvib", "",
             f"Preset `{lab['preset']}`, all six planets at the level shown with the paper's directions (Fig. 5), "
             f"noise-free; {duration:g} s recorded after {transient:g} s of transient per run"
             + (" (`--quick`)." if quick else "."), "",
             "## Figures", "", "![statistics](fig7_8_statistics.png)", "",
             "![time 121](fig6_time_121.png)", "", "![time 378](fig6_time_378.png)", "",
             "![spectra 121](spectra_121.png)", "", "![spectra 378](spectra_378.png)", "",
             "## Statistics (`statistics.csv`)", "",
             "| speed (rad/s) | ecc (µm) | channel | RMS | PTP | mesh contact lost (fraction of time x meshes) |",
             "|---|---|---|---|---|---|"]
    for _, r in df.iterrows():
        lines.append(f"| {r.speed_rad_s:g} | {r.eccentricity_um:g} | {r.channel} | {r.rms:.4g} | {r.ptp:.4g} | "
                     f"{r.contact_loss_fraction:.3f} |")
    lines += ["", "## The paper's conclusions beside planetvib's", "",
              "| claim | paper | planetvib | agrees |", "|---|---|---|---|"]
    for f in findings:
        lines.append(f"| {f['claim']} | {f['paper']} | {f['planetvib']} | {'yes' if f['agrees'] else '**no**'} |")
    lines += ["", "## Why they may differ", "",
              "* The paper's SIMPACK model is a 3-D multibody model with its own (unpublished) gear data; "
              "planetvib's preset chooses teeth, masses, load and damping (all marked ASSUMPTION in "
              "`sim/presets/paper_compound.toml`). Absolute levels therefore differ; trends are what compare.",
              "* Eccentricity enters as a displacement excitation of every mesh at the planet's rotation "
              "frequency relative to the carrier (tens of Hz). At tens of µm it exceeds the static tooth "
              "deflection, so meshes lose contact (column above): the response becomes impact-dominated. "
              "A peak of RMS at an intermediate level, as the paper reports at 121 rad/s, can come from such "
              "contact loss and from the planets floating in their bearing clearance (50 / 32.5 µm), which "
              "absorbs part of the error; whether it appears depends on the load and clearance assumed.",
              "* The paper's accelerations are SIMPACK body accelerations; planetvib's pass through an "
              "anti-alias filter to 25.6 kHz, which removes content above ~11 kHz.",
              "* Which speed vibrates more depends on where the mesh harmonics fall relative to the natural "
              "frequencies (`planetvib modes paper_compound`), i.e. on the assumed stiffness and masses."]
    with atomic_path(folder / "report.md") as tmp:
        tmp.write_text("\n".join(lines) + "\n")
