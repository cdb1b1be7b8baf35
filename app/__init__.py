"""planetvib.app: the jobs that run the stages end to end, above them (beside :mod:`planetvib.cli`).

The stages (``planetvib.sim``, ``planetvib.data``, ``planetvib.features``,
``planetvib.detect``) never import this package; it imports their public
APIs only.

Public API
----------
run_demo, sensor_visibility, visibility
    ``planetvib demo``: a small labelled dataset on the paper preset, its
    features, a detector trained and evaluated under grouped cross-validation,
    a fresh recording scored, ``report.md`` linking every output; how much of
    a run's eccentricity each sensor saw (also ``bench/phase_visibility.py``).
reproduce, ReproduceResult
    ``planetvib reproduce``: the paper's numerical study (its Figs. 6-8) with
    ``statistics.csv``, the figures and ``report.md``.
"""
from planetvib.app._demo import run_demo, sensor_visibility, visibility
from planetvib.app._reproduce import ReproduceResult, reproduce

__all__ = ["run_demo", "sensor_visibility", "visibility", "reproduce", "ReproduceResult"]
