"""planetvib: vibration of planetary gear sets with eccentric planets.

Stages (each its own subpackage, arrows one way):
``planetvib.sim`` -> ``planetvib.data`` -> ``planetvib.features`` -> ``planetvib.detect``,
and on top ``planetvib.app`` (the demo and the paper's study, which run
several stages) and ``planetvib.cli`` (the command).  This root holds only
the version, the exceptions that every stage raises and the modules every
stage shares: :mod:`planetvib.vocab` (the run's defaults, label keys, the
no-noise convention and the feature/label column rule) and
:mod:`planetvib.labels`.
"""
from planetvib._version import __version__
from planetvib.errors import (
    ConfigError,
    ModelError,
    PlanetvibError,
    RecordingError,
)

__all__ = ["__version__", "PlanetvibError", "ConfigError", "RecordingError", "ModelError"]
