"""``planetvib inspect``: describe a recording, a dataset folder or a model file."""
from __future__ import annotations

import json
from pathlib import Path

from planetvib.cli._common import _needs_lines, command


def add_parser(sub) -> None:
    """``inspect FILE_OR_DATASET``: its flags and help."""
    ins = sub.add_parser("inspect", help="describe a recording, a dataset folder or a model file",
                         description="Describe a recording (channels and units, duration, sample rate, labels, "
                                     "whether it was truncated), a dataset folder (runs per class and speed, "
                                     "a histogram of the runs' nominal input speeds, missing or failed runs, "
                                     "total duration and size) or a model file (MODEL.skops: from its card, the "
                                     "channels the model needs with their quantity, unit and place, its encoders "
                                     "by member, its trained speeds).")
    ins.add_argument("path", metavar="FILE_OR_DATASET", help="a recording, a dataset folder or a MODEL.skops")
    ins.add_argument("--json", action="store_true", help="print JSON")


def _describe(rec) -> dict:
    return {"file": str(rec.path), "channels": list(rec.channels), "units": list(rec.units),
            "sample_rate_hz": rec.sample_rate, "n_samples": rec.n_samples, "duration_s": rec.duration,
            "tacho": rec.tacho is not None, "truncated": bool(rec.truncated), "labels": rec.labels}


def _print_dataset(d: dict) -> None:
    print(f"{d['folder']}: {d['runs']} runs, {d['done']} done, {d['pending']} pending, {d['failed']} failed; "
          f"{d['total_duration_s']:.1f} s of signal, {d['total_bytes'] / 1e6:.1f} MB")
    print("  runs per class and speed:")
    for k, v in d["per_class_speed"].items():
        print(f"    {k:<28} " + ", ".join(f"{s}={n}" for s, n in v.items()))
    _print_speed_histogram(d.get("speed_histogram"))
    if d.get("done_not_in_manifest"):
        print(f"  {d['done_not_in_manifest']} of the done runs are recorded on disk but not yet in the manifest "
              "(a generate was stopped); 'planetvib generate --resume' records them")
    if d["missing_files"]:
        print(f"  MISSING files of done runs: {len(d['missing_files'])} (e.g. {d['missing_files'][0]})")
    for r in d["failed_runs"][:5]:
        print(f"  failed {r['run_id']}: {r['error']}")


def _print_speed_histogram(h: dict | None, width: int = 30) -> None:
    """The runs per bin of nominal speed as a bar of '#' (data.dataset_summary's speed_histogram)."""
    if not h or not h["bins"]:
        return
    bins = h["bins"]
    if h["range_rad_s"] is None:
        print(f"  runs per nominal input speed ({h['column']}):")
        names = [f"{b['lo_rad_s']:g} rad/s" for b in bins]
    else:
        lo, hi = h["range_rad_s"]
        print(f"  nominal input speed ({h['column']}), {len(bins)} bins over [{lo:g}, {hi:g}] rad/s:")
        names = [f"[{b['lo_rad_s']:.5g}, {b['hi_rad_s']:.5g}{']' if i == len(bins) - 1 else ')'}"
                 for i, b in enumerate(bins)]
    top = max(b["runs"] for b in bins) or 1
    pad = max(len(n) for n in names)
    for name, b in zip(names, bins):
        bar = "#" * round(width * b["runs"] / top)
        done = "" if b["done"] == b["runs"] else f" ({b['done']} done)"
        print(f"    {name:<{pad}}  {bar:<{width}} {b['runs']}{done}")


def _inspect_model(path: Path, as_json: bool) -> int:
    """``inspect MODEL.skops``: what its card says, first what the model needs of a recording."""
    from planetvib.detect import card_sensors, read_card
    from planetvib.errors import ModelError
    if not path.is_file():
        raise ModelError(f"{path}: no such model file")
    card = read_card(path)
    if as_json:
        print(json.dumps({**card, "sensor_needs": card_sensors(card)}, indent=1, default=str))
        return 0
    classes = ", ".join(map(str, card.get("classes") or []))
    print(f"{path}: {card.get('selected_model')} model of {card.get('target')} ({classes}), trained "
          f"{card.get('created')} with planetvib {card.get('planetvib_version')}")
    print(f"  sensors: {card.get('sensors', 'all')}; a recording must give:")
    for line in _needs_lines(card):
        print("  " + line)
    rng = card.get("trained_speed_range_rad_s")
    print(f"  trained speeds: {rng[0]:.6g}-{rng[1]:.6g} rad/s" if rng else "  trained speeds: unknown")
    return 0


@command("inspect")
def _cmd_inspect(args) -> int:
    import warnings
    from planetvib.data import dataset_summary, is_dataset
    if str(args.path).lower().endswith(".skops"):
        return _inspect_model(Path(args.path), args.json)
    if is_dataset(args.path):
        d = dataset_summary(args.path)
        if args.json:
            print(json.dumps(d, indent=1, default=str))
        else:
            _print_dataset(d)
        return 0
    from planetvib.data import read_recording
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rec = read_recording(args.path)
    d = _describe(rec)
    d["warnings"] = [str(w.message) for w in caught]
    if args.json:
        print(json.dumps(d, indent=1, default=str))
        return 0
    print(f"{d['file']}")
    print(f"  {d['n_samples']} samples at {d['sample_rate_hz']:g} Hz = {d['duration_s']:.4g} s"
          f"{'  (TRUNCATED: recovered the complete part)' if d['truncated'] else ''}")
    for c, u in zip(d["channels"], d["units"]):
        print(f"  channel {c} [{u}]")
    print(f"  tachometer: {'yes' if d['tacho'] else 'no'}")
    if d["labels"]:
        print("  labels:")
        for k, v in d["labels"].items():
            print(f"    {k} = {v}")
    for w in d["warnings"]:
        print(f"  warning: {w}")
    return 0
