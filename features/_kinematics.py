"""Kinematics: the characteristic frequencies of a gear set at its operating speed.

Our recordings carry them in their labels (docs/design.md, "Recording"; written by
``planetvib.sim``): ``speed_rad_s`` (input member), ``carrier_hz``,
``mesh_hz``, ``planet_pass_hz``, one ``<member>_hz`` per central member and
``planet_<set>_hz`` per planet set, the planet's rotation relative to the
carrier.  A foreign recording has none; the user gives them (``mesh_hz``,
``carrier_hz`` and ``planet_hz``: :meth:`Kinematics.from_values`, or a preset
and ``speed_rad_s``: :meth:`Kinematics.from_preset`; the command line's
flags of the same names).

The feature stage works in carrier orders (multiples of the carrier's
rotation frequency), so only the ratios matter once a file is order-tracked:
the mesh order ``mesh_hz / carrier_hz``, the planet orders ``planet_hz /
carrier_hz`` and, to turn the tachometer of the input member into carrier
angle, ``carrier_hz / input_hz``.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any, Iterable, Mapping

from planetvib.errors import ConfigError

__all__ = ["Kinematics"]

_PLANET_KEY = re.compile(r"^planet_(?P<name>.+)_hz$")
# planet_pass_hz is the planet-pass frequency, not a planet set.
_NOT_PLANET_SETS = {"pass"}


def _positive(field: str, value: Any, hint: str | None = None,
              expected: str = "a finite frequency > 0 in Hz") -> float:
    """``value`` as a finite float > 0; else a ConfigError naming ``field`` (the API keyword)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(field, value, expected, hint) from None
    if not (math.isfinite(v) and v > 0):
        raise ConfigError(field, value, expected, hint)
    return v


@dataclass(frozen=True)
class Kinematics:
    """Characteristic frequencies of a planetary set at one operating speed.

    Construct it directly from values a user gives, with
    :meth:`from_labels` from a recording's labels, or with
    :meth:`from_preset` from a preset and an input speed.

    Parameters
    ----------
    mesh_hz : float
        Mesh frequency, Hz (> 0): teeth times the gear's speed relative to
        the carrier.
    carrier_hz : float
        Carrier rotation frequency, Hz (> 0), in the fixed frame.
    planet_hz : tuple of float
        Each planet set's rotation frequency relative to the carrier, Hz
        (> 0); for our recordings one per ``planet_<set>_hz`` label, sorted
        by label name (the paper preset: ``(planet_long_hz,
        planet_short_hz)``).  Feature names use suffix ``p`` for the first
        set, ``p2``, ``p3``, ... for the next ones.  May be empty.
    planet_pass_hz : float, optional
        Planet-pass frequency, Hz (planets per set times the carrier
        frequency relative to a grounded ring).
    input_hz : float, optional
        Rotation frequency of the input member, Hz: the member whose
        once-per-revolution tachometer the recordings carry.  Without it a
        tachometer cannot be related to the carrier, and order tracking falls
        back to the nominal speed.
    planet_sets : tuple of str
        Names of the planet sets, in the order of ``planet_hz`` (for reports
        only; may be empty).
    source : str
        Where the values came from (``"labels"``, ``"user"``, ``"preset ..."``).

    Raises
    ------
    ConfigError
        If a frequency is not finite and > 0, or ``planet_sets`` does not
        match ``planet_hz``.

    Examples
    --------
    A user's values, and the carrier orders the features work in:

    >>> from planetvib.features import Kinematics
    >>> kin = Kinematics(mesh_hz=900.0, carrier_hz=9.0, planet_hz=(36.0,), input_hz=18.0)
    >>> kin.mesh_order, kin.planet_orders, kin.carrier_per_input
    (100.0, (4.0,), 0.5)

    A simulated run's labels (the input frequency from ``speed_rad_s``), and
    a preset at an input speed:

    >>> labels = {"mesh_hz": 900.0, "carrier_hz": 9.0, "planet_long_hz": 36.0, "speed_rad_s": 113.1}
    >>> kin = Kinematics.from_labels(labels)
    >>> kin.planet_sets, round(kin.input_hz, 3), kin.source
    (('long',), 18.0, 'labels')
    >>> kin = Kinematics.from_preset("paper_compound", speed_rad_s=121.0)
    >>> round(kin.mesh_hz, 2), round(kin.carrier_hz, 3), kin.planet_sets, round(kin.mesh_order, 3)
    (898.69, 8.559, ('long', 'short'), 105.0)

    A value out of range names the field:

    >>> Kinematics(mesh_hz=-1.0, carrier_hz=9.0)
    Traceback (most recent call last):
    ...
    planetvib.errors.ConfigError: mesh_hz: got -1.0, expected a finite frequency > 0 in Hz
    """

    mesh_hz: float
    carrier_hz: float
    planet_hz: tuple[float, ...] = ()
    planet_pass_hz: float | None = None
    input_hz: float | None = None
    planet_sets: tuple[str, ...] = ()
    source: str = "user"

    def __post_init__(self) -> None:
        object.__setattr__(self, "mesh_hz", _positive("mesh_hz", self.mesh_hz))
        object.__setattr__(self, "carrier_hz", _positive("carrier_hz", self.carrier_hz))
        planets = self.planet_hz
        if planets is None:
            planets = ()
        elif isinstance(planets, (int, float)):
            planets = (planets,)
        planets = tuple(_positive(f"planet_hz[{i}]", p) for i, p in enumerate(planets))
        object.__setattr__(self, "planet_hz", planets)
        if self.planet_pass_hz is not None:
            object.__setattr__(self, "planet_pass_hz", _positive("planet_pass_hz", self.planet_pass_hz))
        if self.input_hz is not None:
            why = "the input member's rotation frequency, speed_rad_s / 2 pi"
            object.__setattr__(self, "input_hz", _positive("input_hz", self.input_hz, why))
        sets = tuple(str(s) for s in self.planet_sets)
        if sets and len(sets) != len(planets):
            raise ConfigError("planet_sets", sets, f"one name per planet_hz value ({len(planets)})")
        object.__setattr__(self, "planet_sets", sets)

    # --- derived ratios -----------------------------------------------------------

    @property
    def mesh_order(self) -> float:
        """Mesh frequency in carrier orders (``mesh_hz / carrier_hz``)."""
        return self.mesh_hz / self.carrier_hz

    @property
    def planet_orders(self) -> tuple[float, ...]:
        """Each planet set's rotation relative to the carrier, in carrier orders."""
        return tuple(p / self.carrier_hz for p in self.planet_hz)

    @property
    def carrier_per_input(self) -> float | None:
        """Carrier revolutions per input-member revolution, or None without ``input_hz``."""
        return None if self.input_hz is None else self.carrier_hz / self.input_hz

    # --- constructors -----------------------------------------------------------------

    @classmethod
    def from_labels(cls, labels: Mapping[str, Any] | None) -> "Kinematics | None":
        """The kinematics stored in a recording's labels, or None if absent.

        Parameters
        ----------
        labels : mapping or None
            A recording's labels: needs ``mesh_hz`` and ``carrier_hz`` (Hz);
            uses ``planet_<set>_hz`` (sorted by key), ``planet_pass_hz``,
            and the input frequency from ``speed_rad_s`` (rad/s, divided by
            2 pi) or else from ``<input_member>_hz``.

        Returns
        -------
        Kinematics or None
            None when ``mesh_hz`` or ``carrier_hz`` is missing or null.

        Raises
        ------
        ConfigError
            If a kinematic label is present but not a frequency > 0 (the
            field is named ``labels.<key>``).
        """
        if not labels:
            return None
        if labels.get("mesh_hz") is None or labels.get("carrier_hz") is None:
            return None
        keys = sorted(
            k for k in labels
            if (m := _PLANET_KEY.match(str(k))) and m["name"] not in _NOT_PLANET_SETS and labels[k] is not None
        )
        planets = tuple(_positive(f"labels.{k}", labels[k]) for k in keys)
        names = tuple(_PLANET_KEY.match(k)["name"] for k in keys)
        input_hz = None
        if labels.get("speed_rad_s") is not None:
            speed = labels["speed_rad_s"]
            try:
                input_hz = abs(float(speed)) / (2 * math.pi)
            except (TypeError, ValueError):
                raise ConfigError("labels.speed_rad_s", speed, "an input speed in rad/s") from None
        elif labels.get("input_member") and labels.get(f"{labels['input_member']}_hz") is not None:
            key = f"{labels['input_member']}_hz"
            input_hz = _positive(f"labels.{key}", labels[key])
        pp = labels.get("planet_pass_hz")
        return cls(
            mesh_hz=_positive("labels.mesh_hz", labels["mesh_hz"]),
            carrier_hz=_positive("labels.carrier_hz", labels["carrier_hz"]),
            planet_hz=planets,
            planet_pass_hz=None if pp is None else _positive("labels.planet_pass_hz", pp),
            input_hz=input_hz if input_hz else None,
            planet_sets=names,
            source="labels",
        )

    @classmethod
    def from_values(
        cls,
        *,
        mesh_hz: float,
        carrier_hz: float,
        planet_hz: float | Iterable[float] = (),
        planet_pass_hz: float | None = None,
        input_hz: float | None = None,
    ) -> "Kinematics":
        """Kinematics a user gives for a foreign recording (``mesh_hz``, ``carrier_hz``, ``planet_hz``).

        Parameters
        ----------
        mesh_hz : float
            Mesh frequency, Hz.
        carrier_hz : float
            Carrier frequency, Hz.
        planet_hz : float or iterable of float
            Planet rotation relative to the carrier, Hz, one per planet set.
        planet_pass_hz : float, optional
            Planet-pass frequency, Hz.
        input_hz : float, optional
            Rotation frequency of the member that the tachometer sees, Hz.

        Returns
        -------
        Kinematics
        """
        if isinstance(planet_hz, (int, float)):
            planet_hz = (planet_hz,)
        return cls(mesh_hz=mesh_hz, carrier_hz=carrier_hz, planet_hz=tuple(planet_hz),
                   planet_pass_hz=planet_pass_hz, input_hz=input_hz, source="user")

    @classmethod
    def from_preset(cls, preset: Any, *, speed_rad_s: float) -> "Kinematics":
        """Kinematics of a preset gear set at an input speed.

        Parameters
        ----------
        preset : str, path or planetvib.sim.System
            A preset name, a TOML file, or a loaded system.
        speed_rad_s : float
            Input-member speed, rad/s (> 0).

        Returns
        -------
        Kinematics
            From the same characteristic frequencies that the simulator
            writes into its labels.
        """
        speed = _positive("speed_rad_s", speed_rad_s, expected="a finite speed > 0 in rad/s")
        # sim is upstream of features; imported here so that the feature
        # stage does not load the gear model unless asked to.
        from planetvib import sim

        system = sim.load_preset(preset) if isinstance(preset, (str, bytes)) or hasattr(preset, "__fspath__") \
            else preset
        freqs = sim.characteristic_frequencies
        labels = {k: float(v) for k, v in freqs(system, speed).items()}
        labels["speed_rad_s"] = speed
        kin = cls.from_labels(labels)
        return cls(mesh_hz=kin.mesh_hz, carrier_hz=kin.carrier_hz, planet_hz=kin.planet_hz,
                   planet_pass_hz=kin.planet_pass_hz, input_hz=kin.input_hz, planet_sets=kin.planet_sets,
                   source=f"preset {getattr(system, 'name', preset)} at {speed:g} rad/s")

    def to_dict(self) -> dict:
        """JSON-ready dict of the values (Hz)."""
        return {"mesh_hz": self.mesh_hz, "carrier_hz": self.carrier_hz, "planet_hz": list(self.planet_hz),
                "planet_pass_hz": self.planet_pass_hz, "input_hz": self.input_hz,
                "planet_sets": list(self.planet_sets), "source": self.source}
