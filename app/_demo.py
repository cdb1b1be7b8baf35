"""``planetvib demo``: the main job on built-in defaults, end to end.

1. generate a small labelled dataset on the paper preset (every severity
   class, each run at its own input speed drawn in 100-400 rad/s, several
   seeds with nuisance variation, 20 dB SNR, ring-2 accelerometers and two
   shaft encoders);
2. extract the condition features;
3. train a detector (candidates compared under grouped cross-validation);
4. evaluate it honestly (grouped figures, held-out seeds, cross-speed, the
   leaky split beside them, confusion matrix);
5. simulate one fresh recording the detector never saw (its own seed,
   eccentricity and phases, at a speed no training run had) and score it;
6. write ``report.md`` linking every output.

Each step is the public function of its stage; the same steps are commands
(``planetvib generate``, ``features``, ``train``, ``evaluate``, ``simulate``,
``score``) for a user's own runs.  The dataset is resumable: rerunning the
demo into the same folder reuses the finished runs.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

from planetvib import vocab
from planetvib._io import atomic_path

#: The demo's sweep: 9 levels x 6 seeds = 54 runs of 2 s, each at its own
#: input speed drawn uniformly in DEMO_SPEED_RANGE (rad/s).
DEMO_LEVELS_UM = (0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0)
DEMO_SPEED_RANGE = (100.0, 400.0)
DEMO_SEEDS = 6
DEMO_DURATION_S = vocab.DEFAULT_DURATION_S
#: The fresh run's input speed (rad/s): inside the trained range, at no training run's speed.
DEMO_FRESH_SPEED = 250.0
#: Where the demo's dataset goes: a folder of its own for this sweep, so that a
#: demo folder from before (two speeds, ``dataset/``) is left as it is.
DEMO_DATASET = "dataset_speed_range"
#: The extraction options of the demo's table, saved with it and in the model's card (what scoring repeats).
DEMO_EXTRACTION = {"window_revs": vocab.DEFAULT_WINDOW_REVS, "sidebands": vocab.DEFAULT_SIDEBANDS}


def run_demo(folder, *, jobs: int = 2, progress: bool = True, quick: bool = False, log=print) -> dict:
    """Run the demo into ``folder``; returns a summary dict (also in
    ``summary.json``).  ``quick`` shrinks the dataset for tests.

    Examples
    --------
    The whole job takes about two minutes on two cores (``planetvib demo``):

    >>> s = run_demo("demo", jobs=2, progress=False)  # doctest: +SKIP
    >>> s["selected_model"], round(s["balanced_accuracy"], 2)  # doctest: +SKIP
    ('hgb', 0.9)
    >>> s["fresh"]["predicted_class"]  # doctest: +SKIP
    'moderate'
    """
    from planetvib.data import DatasetSpec, generate_dataset

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    times = {}
    spec = DatasetSpec(eccentricities_um=(0.0, 20.0, 40.0, 80.0) if quick else DEMO_LEVELS_UM,
                       speeds_rad_s=(), speed_range_rad_s=DEMO_SPEED_RANGE, seeds=4 if quick else DEMO_SEEDS,
                       duration_s=0.6 if quick else DEMO_DURATION_S, transient_s=0.1 if quick else 0.2,
                       snr_db=(20.0,))
    dataset = folder / DEMO_DATASET
    log(f"[1/5] generating {len(spec.eccentricities_um) * spec.seeds} runs, each at its own speed in "
        f"{DEMO_SPEED_RANGE[0]:g}-{DEMO_SPEED_RANGE[1]:g} rad/s, into {dataset}")
    gen = generate_dataset(dataset, spec, jobs=jobs, progress=progress)
    times["generate_s"] = time.perf_counter() - t0
    log("      " + gen.summary())
    df, feat_path = _features(folder, dataset, jobs=jobs, progress=progress, log=log, times=times)
    tm, ev, model_path = _train_and_evaluate(folder, df, log=log, times=times)
    t = time.perf_counter()
    fresh = _score_fresh(folder, tm, model_path, df, quick=quick, progress=progress, log=log)
    times["fresh_s"] = time.perf_counter() - t
    times["total_s"] = time.perf_counter() - t0
    summary = {"dataset": str(dataset), "trained_speed_range_rad_s": tm.card.get("trained_speed_range_rad_s"),
               "runs": gen.planned, "features": str(feat_path),
               "windows": int(len(df)), "model": str(model_path), "selected_model": tm.card["selected_model"],
               "balanced_accuracy": ev["balanced_accuracy"], "macro_f1": ev["macro_f1"], "mae_um": ev["mae_um"],
               "leaky_balanced_accuracy": ev["leaky_balanced_accuracy"], "cross_speed": ev["cross_speed"],
               "fresh": fresh, "sensor_sets": ev.get("sensor_sets"), "times_s": times}
    with atomic_path(folder / "summary.json") as tmp:
        tmp.write_text(json.dumps(summary, indent=1, default=str))
    _report(folder, summary, ev)
    log(f"done in {times['total_s']:.0f} s: grouped balanced accuracy {ev['balanced_accuracy']:.3f} "
        f"(leaky split would say {ev['leaky_balanced_accuracy']:.3f}); fresh run {fresh['true_eccentricity_um']:g} µm "
        f"({fresh['true_class']}) scored as {fresh['predicted_class']} "
        f"({fresh['estimated_eccentricity_um']:.0f} µm estimated); report: {folder / 'report.md'}")
    return summary


def _features(folder: Path, dataset: Path, *, jobs: int, progress: bool, log, times: dict):
    """Step 2: the dataset's feature table, saved as ``features.parquet``; (table, its path)."""
    from planetvib.features import feature_table, save_features

    t = time.perf_counter()
    log("[2/5] extracting features")
    df, rep = feature_table([dataset], jobs=jobs, progress=progress, **DEMO_EXTRACTION)
    df.attrs["extraction"] = dict(DEMO_EXTRACTION)
    feat_path = folder / "features.parquet"
    save_features(df, feat_path)
    times["features_s"] = time.perf_counter() - t
    log("      " + rep.summary().replace("\n", "\n      "))
    return df, feat_path


def _train_and_evaluate(folder: Path, df, *, log, times: dict):
    """Steps 3 and 4: train on the table, evaluate the trained configuration, save the model with the
    evaluation in its card; (model, evaluation report, model path)."""
    from planetvib.detect import evaluate, train

    t = time.perf_counter()
    log("[3/5] training (logistic regression, random forest, gradient boosting, SVM and the pattern estimator "
        "under grouped CV)")
    tm = train(df, progress=False)
    tm.card["extraction"] = dict(DEMO_EXTRACTION)
    model_path = folder / "model.skops"
    t_ev = time.perf_counter()
    log("[4/5] evaluating (grouped folds, held-out seeds, cross-speed, leaky split beside them)")
    # the trained model's configuration, so the report says how train chose it (not "named by the user")
    ev = evaluate(df, model=tm, report_dir=folder / "evaluation")
    tm.card["evaluation"] = {k: ev[k] for k in ("splitter", "balanced_accuracy", "macro_f1", "mae_um",
                                                "leaky_balanced_accuracy", "cross_speed", "classes",
                                                "confusion_matrix")}
    tm.save(model_path)
    times["train_s"] = t_ev - t
    times["evaluate_s"] = time.perf_counter() - t_ev
    return tm, ev, model_path


def _score_fresh(folder: Path, tm, model_path: Path, df, *, quick: bool, progress: bool, log) -> dict:
    """Step 5: a fresh recording the detector never saw, simulated, written and scored by the saved
    model; what the summary says of it (``summary["fresh"]``)."""
    from planetvib.data import write_recording
    from planetvib.detect import TrainedModel, train
    from planetvib.features import feature_table
    from planetvib.sim import Scenario, in_phase_share, planet_arrays, simulate

    # its phases drawn from its seed, as the training runs' are: a run of fixed phases near the pure in-phase
    # pattern (17, 140, 260, 33, 190, 300 degrees until issue 18) is rarer than any of the 54 training runs,
    # and the domain check rightly called it out of domain (its fm4 and envelope kurtosis above their range)
    fresh = Scenario(speed_rad_s=DEMO_FRESH_SPEED, eccentricity_um=50.0, duration_s=10.0 if not quick else 1.0,
                     snr_db=20.0, seed=424242)
    log(f"[5/5] simulating a fresh recording the detector never saw ({fresh.eccentricity_um:g} µm, "
        f"{fresh.speed_rad_s:g} rad/s, its own seed and phases) and scoring it")
    sim = simulate(fresh, progress=progress)
    fresh_path = folder / "fresh.mcap"
    write_recording(fresh_path, samples=sim.samples, sample_rate=sim.sample_rate, channels=sim.channels,
                    units=sim.units, labels=sim.labels, scenario_json=fresh.to_json(), tacho=sim.tacho,
                    encoders=sim.encoders)
    loaded = TrainedModel.from_file(model_path)
    fdf, _ = feature_table([fresh_path], progress=False, **DEMO_EXTRACTION)
    t_score = time.perf_counter()
    s = loaded.score_table(fdf)[0]
    score_s = time.perf_counter() - t_score
    # what the ring accelerometers alone would have said of the same file, and
    # how much of the fresh run's eccentricity each sensor saw
    accel = None
    if tm.card.get("sensors") == "all" and "encoders" in (tm.card.get("sensor_needs") or {}):
        accel_model = train(df, model=tm.card["selected_model"], sensors="accel", progress=False)
        a = accel_model.score_table(fdf)[0]
        accel = {k: a[k] for k in ("class", "eccentricity_um")}
    seen = sensor_visibility(fresh, sim)
    shares = in_phase_share(sim.system, *planet_arrays(sim.system, fresh))
    trained = sorted(float(v) for v in df.groupby("scenario_hash")["speed_rad_s"].first())
    nearest = min(trained, key=lambda v: abs(v - fresh.speed_rad_s)) if trained else None
    return {"file": str(fresh_path), "true_eccentricity_um": fresh.eccentricity_um,
            "true_class": sim.labels["severity"], "predicted_class": s["class"],
            "probabilities": s["probabilities"], "estimated_eccentricity_um": s["eccentricity_um"],
            "in_domain": s["in_domain"], "score_s": score_s,
            "speed_rad_s": fresh.speed_rad_s, "nearest_training_speed_rad_s": nearest,
            "in_phase_share": shares, "sensor_visibility": seen, "accel_only": accel}


def sensor_visibility(scenario, sim) -> dict:
    """How much of a run's eccentricity each sensor saw: :func:`visibility` of
    a noise-free copy of the run against its twin without eccentricity (the
    same seed, so the same encoder disc errors), so that the difference is
    the eccentricity's alone.

    Examples
    --------
    A 20 µm run with both shaft encoders: every sensor's RMS difference
    against the eccentricity-free twin, in the sensor's unit.

    >>> from planetvib.sim import Scenario, simulate
    >>> sc = Scenario(duration_s=0.05, transient_s=0.02, eccentricity_um=20.0, encoders=("sun", "carrier"))
    >>> seen = sensor_visibility(sc, simulate(sc))
    >>> sorted(seen)
    ['enc.carrier.ias', 'enc.sun.ias', 'ring2.alpha_z', 'ring2.ax', 'ring2.ay', 'te.sun-carrier']
    >>> seen["te.sun-carrier"]["unit"], seen["te.sun-carrier"]["rms_difference"] > 100.0
    ('µrad', True)
    """
    from planetvib.sim import simulate

    clean = scenario.replace(snr_db=vocab.NO_NOISE_SNR_DB)
    run = simulate(clean, system=sim.system)
    twin = simulate(clean.replace(eccentricity_um=0.0, planet_eccentricity_um=None), system=sim.system)
    return visibility(run, twin)


def _angle_difference(a, b) -> float:
    """RMS of ``a - b`` for two (angle, value) signals, ``b`` interpolated onto
    ``a``'s angle grid over the span they share."""
    import numpy as np

    (xa, ya), (xb, yb) = a, b
    keep = (xa >= max(xa[0], xb[0])) & (xa <= min(xa[-1], xb[-1]))
    return float(np.sqrt(np.mean((ya[keep] - np.interp(xa[keep], xb, yb)) ** 2)))


def visibility(run, twin) -> dict:
    """Per sensor, the RMS of ``run`` minus ``twin`` (two simulations of one
    preset, speed and seed) beside the RMS of ``run`` itself.

    Sensors: each vibration channel (its unit); each encoder's elapsed-time
    IAS (``enc.<name>.ias``, rad/s, on its mark grid); the transmission error
    between the two encoders (``te.<in>-<out>``, µrad, uniform in carrier
    angle; :func:`planetvib.features.transmission_error`) when the run has
    two.  Used by the demo's report and ``bench/phase_visibility.py``.

    Examples
    --------
    >>> from planetvib.sim import Scenario, simulate
    >>> sc = Scenario(duration_s=0.05, transient_s=0.02, eccentricity_um=20.0, snr_db=float("inf"))
    >>> seen = visibility(simulate(sc), simulate(sc.replace(eccentricity_um=0.0)))
    >>> seen["ring2.ax"]["unit"], seen["ring2.ax"]["rms_difference"] > 0.0
    ('m/s^2', True)
    """
    import numpy as np

    from planetvib.features import ias, transmission_error

    out = {}
    for j, ch in enumerate(run.channels):
        x = run.samples[:, j].astype(float)
        d = x - twin.samples[:, j].astype(float)
        out[ch] = {"unit": run.units[j], "rms_difference": float(np.sqrt(np.mean(d ** 2))),
                   "rms": float(np.sqrt(np.mean(x ** 2)))}
    for name, tr in run.encoders.items():
        sig = ias(tr)
        out[f"enc.{name}.ias"] = {"unit": "rad/s", "rms_difference": _angle_difference(sig, ias(twin.encoders[name])),
                                  "rms": float(np.std(sig[1]))}
    names = list(run.encoders)
    if len(names) == 2:
        lab = run.labels
        a, b = (run.encoders[n] for n in names)
        kw = {"ratio": lab[vocab.member_hz_label(b.member)] / lab[vocab.member_hz_label(a.member)],
              "carrier_per_input": lab[vocab.LABEL_CARRIER_HZ] / lab[vocab.member_hz_label(a.member)],
              "samples_per_rev": 2048}
        te = transmission_error(a, b, **kw)
        te0 = transmission_error(twin.encoders[names[0]], twin.encoders[names[1]], **kw)
        out[f"te.{a.name}-{b.name}"] = {"unit": "µrad", "rms_difference": _angle_difference(te, te0) * 1e6,
                                        "rms": float(np.sqrt(np.mean(te[1] ** 2)) * 1e6)}
    return out


def _report(folder: Path, s: dict, ev: dict) -> None:
    f = s["fresh"]
    L = ["# planetvib demo", "",
         "Every output of the demo, and what it says. Each step is also a command (shown).", "",
         "| step | command | output |", "|---|---|---|",
         f"| dataset: {s['runs']} simulated runs, each at its own speed in {DEMO_SPEED_RANGE[0]:g}-"
         f"{DEMO_SPEED_RANGE[1]:g} rad/s | `planetvib generate --speed-range {DEMO_SPEED_RANGE[0]:g}:"
         f"{DEMO_SPEED_RANGE[1]:g}` | [{DEMO_DATASET}/manifest.parquet]({DEMO_DATASET}/manifest.parquet), "
         f"`{DEMO_DATASET}/runs/*.mcap` |",
         f"| features: {s['windows']} windows | `planetvib features dataset -o features.parquet` | [features.parquet](features.parquet) |",
         f"| detector: {s['selected_model']} | `planetvib train features.parquet -o model.skops` | [model.skops](model.skops), [model.card.json](model.card.json) |",
         "| evaluation | `planetvib evaluate features.parquet --report evaluation` | [evaluation/report.md](evaluation/report.md), [confusion matrix](evaluation/confusion_matrix.png) |",
         "| a fresh recording | `planetvib simulate ... -o fresh.mcap` | [fresh.mcap](fresh.mcap) |",
         "| its verdict | `planetvib score fresh.mcap --model model.skops` | below |", "",
         "## Evaluation (grouped by run: no run on both sides of a split)", "",
         f"* balanced accuracy {ev['balanced_accuracy']:.3f}, macro-F1 {ev['macro_f1']:.3f}, "
         f"eccentricity MAE {ev['mae_um']:.1f} µm" if ev["mae_um"] is not None else
         f"* balanced accuracy {ev['balanced_accuracy']:.3f}, macro-F1 {ev['macro_f1']:.3f}",
         f"* the same model under a leaky window-random split: {ev['leaky_balanced_accuracy']:.3f} "
         "(what an ungrouped evaluation would have claimed)"]
    for e in ev.get("cross_speed") or []:
        L.append(f"* trained at {e['train_speed_rad_s']:g} rad/s, tested at {e['test_speed_rad_s']:g}: "
                 f"balanced accuracy {e['balanced_accuracy']:.3f}")
    L += ["", "![confusion matrix](evaluation/confusion_matrix.png)", "",
          "## The fresh recording", "",
          f"* truth: {f['true_eccentricity_um']:g} µm on every planet ({f['true_class']}), at "
          f"{f['speed_rad_s']:g} rad/s: no training run had that speed (the nearest had "
          f"{f['nearest_training_speed_rad_s']:.1f} rad/s; the model was trained over "
          + ("-".join(f"{v:.0f}" for v in s["trained_speed_range_rad_s"]) if s.get("trained_speed_range_rad_s")
             else "an unrecorded range") + " rad/s)",
          f"* verdict: **{f['predicted_class']}**, estimated {f['estimated_eccentricity_um']:.1f} µm, "
          f"{'inside' if f['in_domain'] else 'OUTSIDE'} the training domain",
          "* probabilities: " + ", ".join(f"{k} {v:.2f}" for k, v in f["probabilities"].items()),
          "* its eccentricity pattern: " + " and ".join(f"{100 * v:.0f} %" for v in f["in_phase_share"])
          + " of the energy of the two planet sets is in the in-phase pattern (every planet eccentric the same "
          "way relative to its own meshes; 33 % on average over random phases). Ring 2 barely sees that pattern "
          "(37-51 dB below a sequential one at 121 rad/s, about 20 dB at 378 rad/s, `bench/phase_visibility.py`), "
          "so a detector on ring 2 "
          "alone reads a run with a large in-phase share as less eccentric than it is (README, \"What limits "
          "the detector\"); the transmission error between the shaft encoders sees it (the table below).",
          f"* scoring took {f['score_s'] * 1e3:.0f} ms (features extracted beforehand)", ""]
    if f.get("accel_only"):
        a = f["accel_only"]
        L += [f"* the same configuration trained on the ring-2 accelerometers alone calls it **{a['class']}** "
              f"({a['eccentricity_um']:.1f} µm estimated)", ""]
    L += ["### What each sensor saw of it", "",
          "RMS of the fresh run minus its twin without eccentricity (same seed, both noise-free), beside the "
          "run's own RMS. The ring accelerometers see the sequential patterns; the transmission error between "
          "the input and output encoders sees the in-phase one.", "",
          "| sensor | unit | RMS of the eccentricity's part | RMS of the signal |", "|---|---|---|---|"]
    L += [f"| `{k}` | {v['unit']} | {v['rms_difference']:.4g} | {v['rms']:.4g} |"
          for k, v in f["sensor_visibility"].items()]
    sets = s.get("sensor_sets") or {}
    if sets:
        from planetvib.detect import SET_HEADS
        L += ["", "### Held-out seeds by sensor set", "",
              "| sensor set | balanced accuracy (windows) | file verdicts | MAE (µm) |", "|---|---|---|---|"]
        L += [f"| {SET_HEADS.get(k, k)} | {_num(v.get('balanced_accuracy'))} | "
              f"{_num(v.get('file_balanced_accuracy'))} | {_num(v.get('mae_um'), 1)} |" for k, v in sets.items()]
    L += ["",
          "## Times (s)", "", "| step | s |", "|---|---|"]
    L += [f"| {k[:-2]} | {v:.1f} |" for k, v in s["times_s"].items()]
    with atomic_path(folder / "report.md") as tmp:
        tmp.write_text("\n".join(L) + "\n")


def _num(v, nd: int = 3) -> str:
    return "n/a" if v is None else f"{v:.{nd}f}"
