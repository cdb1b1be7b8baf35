"""Reading speed: planetvib's readers against mcap_ros2's decoder, in MB/s of
message data, on the same files in the same run:

* a planetvib recording (VibrationBlock messages, 60 s, 3 channels, 25.6 kHz);
* a ROS 2 ``sensor_msgs/msg/Imu`` recording (one sample per message, as ROS 2
  and Foxglove record; 100 000 messages).

Run: ``python bench/read.py [--quick]``; last line
``ours_mcap_MBps=<a> ros2_mcap_MBps=<b> ours_imu_MBps=<c> ros2_imu_MBps=<d>``.

Chunks (issue 18): ``python bench/read.py --chunks [--quick]`` writes the
same signal (what a default ``planetvib simulate`` writes: 3 channels at
25.6 kHz, the tachometer, encoders ``ring1`` and ``sun`` of 1024 lines on an
80 MHz clock, ~19.7k and ~22.7k edges/s, in 0.1 s blocks) once per chunk
rule: the old 1 MiB chunks (``chunk_s=None``) and chunks of at most
``chunk_s`` seconds.  For each it prints the file size, the best-of-5 read
time of ``read_recording`` (both as ratios to the old rule, same run), the
chunk count, and the signal a 10 s file loses when cut at 60 % of its bytes
(6 s minus what reads back) and at its worst over 200 cuts between 40 % and
80 %; then the 60 % loss of both rules for 1, 3, 12 and 64 channels
without encoders.  Last line
``chunk_s=0.25 size_ratio=<a> read_time_ratio=<b> lost_at_60pct_s=<c> old_lost_at_60pct_s=<d>``.

Measured (AMD EPYC, 2 cores shared with other work, one run; read times
vary by ~10 % from run to run)::

    chunk rules on a simulate-like run (60 s, 3 channels + tacho + 2 encoders at 25600 Hz), CPU AMD EPYC:
      1 MiB (old)     43 chunks  size  23.600 MB (1.0000x)  read  127.4 ms (1.00x)  write  0.32 s (1.00x)  lost at 60 %: 0.40 s, worst 40-80 %: 1.39 s
      1 s             60 chunks  size  23.615 MB (1.0006x)  read  126.3 ms (0.99x)  write  0.34 s (1.06x)  lost at 60 %: 0.00 s, worst 40-80 %: 0.99 s
      0.5 s          120 chunks  size  23.694 MB (1.0040x)  read  129.7 ms (1.02x)  write  0.37 s (1.15x)  lost at 60 %: 0.00 s, worst 40-80 %: 0.49 s
      0.25 s         300 chunks  size  23.680 MB (1.0034x)  read  139.9 ms (1.10x)  write  0.33 s (1.01x)  lost at 60 %: 0.00 s, worst 40-80 %: 0.19 s
      0.1 s          600 chunks  size  23.617 MB (1.0007x)  read  292.8 ms (2.30x)  write  0.64 s (1.99x)  lost at 60 %: 0.00 s, worst 40-80 %: 0.09 s
       1 channels + tacho, 1 MiB (old)  lost at 60 %: 0.90 s, worst 40-80 %: 5.03 s
       1 channels + tacho, 0.25 s       lost at 60 %: 0.00 s, worst 40-80 %: 0.16 s
       3 channels + tacho, 1 MiB (old)  lost at 60 %: 0.80 s, worst 40-80 %: 2.53 s
       3 channels + tacho, 0.25 s       lost at 60 %: 0.00 s, worst 40-80 %: 0.18 s
      12 channels + tacho, 1 MiB (old)  lost at 60 %: 0.40 s, worst 40-80 %: 0.78 s
      12 channels + tacho, 0.25 s       lost at 60 %: 0.00 s, worst 40-80 %: 0.19 s
      64 channels + tacho, 1 MiB (old)  lost at 60 %: 0.00 s, worst 40-80 %: 0.19 s
      64 channels + tacho, 0.25 s       lost at 60 %: 0.00 s, worst 40-80 %: 0.19 s
    chunk_s=0.25 size_ratio=1.0034 read_time_ratio=1.10 lost_at_60pct_s=0.00 old_lost_at_60pct_s=0.40

An earlier run of the same command gave read_time_ratio=0.93 for 0.25 s (and
0.84x-1.06x for the other rules): the read times differ by less than the
run-to-run noise here, the sizes by 0.34 %.
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from _machine import cpu_name  # bench/_machine.py (bench/ is the script's folder, first on sys.path)

import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from planetvib.data import read_recording, write_recording
from planetvib.encoders import EncoderTrack


def best_of(fn, n=3):
    out = None
    best = float("inf")
    for _ in range(n):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def message_bytes(path, topic):
    total = 0
    with open(path, "rb") as f:
        for _, _, msg in make_reader(f).iter_messages(topics=[topic]):
            total += len(msg.data)
    return total


def ros2_decode(path, topic, field):
    rows = []
    with open(path, "rb") as f:
        for _, _, _, m in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(topics=[topic]):
            rows.append(field(m))
    return rows


def write_imu(path, n, rate):
    from mcap_ros2.writer import Writer
    from planetvib.data import IMU_SCHEMA_TEXT
    with open(path, "wb") as f:
        w = Writer(f)
        schema = w.register_msgdef("sensor_msgs/msg/Imu", IMU_SCHEMA_TEXT)
        rng = np.random.default_rng(0)
        acc = rng.normal(size=(n, 3))
        for i in range(n):
            ns = int(i * 1e9 / rate)
            w.write_message(topic="/imu", schema=schema, log_time=ns, publish_time=ns, message={
                "header": {"stamp": {"sec": ns // 10 ** 9, "nanosec": ns % 10 ** 9}, "frame_id": "imu"},
                "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}, "orientation_covariance": [0.0] * 9,
                "angular_velocity": {"x": 0.0, "y": 0.0, "z": 0.0}, "angular_velocity_covariance": [0.0] * 9,
                "linear_acceleration": {"x": float(acc[i, 0]), "y": float(acc[i, 1]), "z": float(acc[i, 2])},
                "linear_acceleration_covariance": [0.0] * 9})
        w.finish()


def simulate_like(dur, fs, n_channels=3, encoders=True):
    """Signal, tachometer and encoder tracks shaped like a default ``planetvib simulate`` run."""
    rng = np.random.default_rng(3)
    n = int(round(dur * fs))
    x = rng.normal(size=(n, n_channels)) * 50.0
    tacho = (np.arange(n) % 1330 < 10).astype(float)  # a pulse train (about 19 rev/s)
    tracks = {}
    if encoders:
        clock = 80e6
        for name, edges_per_s in (("ring1", 19_720.0), ("sun", 22_700.0)):
            t = np.arange(int(dur * edges_per_s)) / edges_per_s
            t = t * (1 + 1e-3 * np.sin(2 * np.pi * 3 * t)) + 1e-6
            ticks = np.unique(np.rint(t * clock))
            tracks[name] = EncoderTrack(member=name, lines_per_rev=1024, times=ticks / clock, clock_hz=clock,
                                        name=name)
    names = [f"ring2.c{k}" for k in range(n_channels)]
    return x, tacho, tracks, names


def write_like(path, x, tacho, tracks, names, fs, chunk_s):
    write_recording(path, samples=x, sample_rate=fs, channels=names, units=["m/s^2"] * len(names),
                    labels={"severity": "none"}, scenario_json='{"note": "bench"}', tacho=tacho,
                    encoders=tracks or None, chunk_s=chunk_s)


def chunk_count(path):
    with open(path, "rb") as f:
        return len(make_reader(f).get_summary().chunk_indexes)


def lost_when_cut(path, dur, fractions, d):
    """Seconds of signal lost by a cut at each fraction of the bytes: (fraction x dur) - what reads back."""
    import warnings
    data = Path(path).read_bytes()
    cut = d / "cut.mcap"
    out = []
    for frac in fractions:
        cut.write_bytes(data[: int(frac * len(data))])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                got = read_recording(cut).duration
            except Exception:  # noqa: BLE001 - nothing complete before the cut
                got = 0.0
        out.append(frac * dur - got)
    return out


def chunks(quick):
    fs = 25600.0
    dur = 10.0 if quick else 60.0
    rules = [None, 1.0, 0.5, 0.25, 0.1]
    print(f"chunk rules on a simulate-like run ({dur:g} s, 3 channels + tacho + 2 encoders at {fs:g} Hz), "
          f"CPU {cpu_name()}:", flush=True)
    rows = {}
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        x, tacho, tracks, names = simulate_like(dur, fs)
        x10, tacho10, tracks10, _ = simulate_like(10.0, fs)
        for rule in rules:
            path = d / f"run_{rule}.mcap"
            t = time.perf_counter()
            write_like(path, x, tacho, tracks, names, fs, rule)
            t_write = time.perf_counter() - t
            t_read, rec = best_of(lambda: read_recording(path), 5)
            assert rec.n_samples == len(x) and not rec.truncated
            ten = d / f"ten_{rule}.mcap"
            write_like(ten, x10, tacho10, tracks10, names, fs, rule)
            lost60 = lost_when_cut(ten, 10.0, [0.6], d)[0]
            worst = max(lost_when_cut(ten, 10.0, np.linspace(0.4, 0.8, 40 if quick else 200), d))
            rows[rule] = (path.stat().st_size, t_read, t_write, chunk_count(path), lost60, worst)
        size0, read0, write0 = rows[None][:3]
        for rule, (size, t_read, t_write, n_chunks, lost60, worst) in rows.items():
            label = "1 MiB (old)" if rule is None else f"{rule:g} s"
            print(f"  {label:12s} {n_chunks:5d} chunks  size {size / 1e6:7.3f} MB ({size / size0:.4f}x)  "
                  f"read {t_read * 1e3:6.1f} ms ({t_read / read0:.2f}x)  write {t_write:5.2f} s "
                  f"({t_write / write0:.2f}x)  lost at 60 %: {lost60:.2f} s, worst 40-80 %: {worst:.2f} s",
                  flush=True)
        from planetvib.data._mcap import DEFAULT_CHUNK_S
        for n_ch in (1, 3, 12, 64):
            xs, ts, _, nm = simulate_like(10.0, fs, n_channels=n_ch, encoders=False)
            for rule in (None, DEFAULT_CHUNK_S):
                path = d / f"ch{n_ch}_{rule}.mcap"
                write_like(path, xs, ts, {}, nm, fs, rule)
                lost = lost_when_cut(path, 10.0, [0.6], d)[0]
                worst = max(lost_when_cut(path, 10.0, np.linspace(0.4, 0.8, 40), d))
                label = "1 MiB (old)" if rule is None else f"{rule:g} s"
                print(f"  {n_ch:2d} channels + tacho, {label:12s} lost at 60 %: {lost:.2f} s, "
                      f"worst 40-80 %: {worst:.2f} s", flush=True)
    new = rows[DEFAULT_CHUNK_S]
    print(f"chunk_s={DEFAULT_CHUNK_S:g} size_ratio={new[0] / size0:.4f} read_time_ratio={new[1] / read0:.2f} "
          f"lost_at_60pct_s={new[4]:.2f} old_lost_at_60pct_s={rows[None][4]:.2f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--chunks", action="store_true", help="compare chunk rules (size, read speed, loss on a cut)")
    a = ap.parse_args()
    if a.chunks:
        chunks(a.quick)
        return
    dur = 10.0 if a.quick else 60.0
    n_imu = 20_000 if a.quick else 100_000
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        fs = 25600.0
        x = np.random.default_rng(1).normal(size=(int(dur * fs), 3))
        ours = d / "run.mcap"
        write_recording(ours, samples=x, sample_rate=fs, channels=["ring2.alpha_z", "ring2.ax", "ring2.ay"],
                        units=["rad/s^2", "m/s^2", "m/s^2"], labels={})
        mb = message_bytes(ours, "/ring2/accel") / 1e6
        t_ours, rec = best_of(lambda: read_recording(ours))
        t_ros, rows = best_of(lambda: ros2_decode(ours, "/ring2/accel", lambda m: np.asarray(m.samples, np.float32)), 1)
        assert np.array_equal(np.concatenate(rows), rec.samples.astype(np.float32).ravel())
        print(f"planetvib MCAP ({mb:.1f} MB of messages): planetvib {mb / t_ours:.0f} MB/s, "
              f"mcap_ros2 {mb / t_ros:.1f} MB/s ({t_ros / t_ours:.0f}x)", flush=True)

        imu = d / "imu.mcap"
        write_imu(imu, n_imu, 1000.0)
        mbi = message_bytes(imu, "/imu") / 1e6
        t_oi, reci = best_of(lambda: read_recording(imu))
        t_ri, rowsi = best_of(lambda: ros2_decode(imu, "/imu", lambda m: (m.linear_acceleration.x,
                                                                        m.linear_acceleration.y,
                                                                        m.linear_acceleration.z)), 1)
        assert np.array_equal(np.array(rowsi), reci.samples[:, [reci.channels.index(c) for c in
                                                               ("imu.ax", "imu.ay", "imu.az")]])
        print(f"ROS 2 Imu MCAP ({n_imu} messages, {mbi:.1f} MB): planetvib {mbi / t_oi:.0f} MB/s, "
              f"mcap_ros2 {mbi / t_ri:.1f} MB/s ({t_ri / t_oi:.0f}x)", flush=True)
    print(f"ours_mcap_MBps={mb / t_ours:.0f} ros2_mcap_MBps={mb / t_ros:.1f} ours_imu_MBps={mbi / t_oi:.0f} "
          f"ros2_imu_MBps={mbi / t_ri:.1f}")


if __name__ == "__main__":
    main()
