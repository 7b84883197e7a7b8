"""A stream's channels as 3D points: which channels hold each point's x, y and z (and a residual
where the source sends one), from the channel labels, and the unit that makes them metres.

Labels seen in the wild: "LASI_X", "LASI.x", "LASI X", "Subject:LASI_X", "LASI_PositionX" (with
a channel type "PositionX"), "LASI_Residual"; a channel's <unit> says millimeters, centimeters or
meters. A channel that fits no point, a point without all three axes, or a unit we cannot read is
an error naming the stream and the channel."""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

UNITS = {"m": 1.0, "meter": 1.0, "meters": 1.0, "metre": 1.0, "metres": 1.0,
         "cm": 0.01, "centimeter": 0.01, "centimeters": 0.01, "centimetre": 0.01, "centimetres": 0.01,
         "mm": 0.001, "millimeter": 0.001, "millimeters": 0.001, "millimetre": 0.001, "millimetres": 0.001}

_AXIS = re.compile(r"^(?P<name>.*?)[\s_.:\-]*(?:pos(?:ition)?[\s_]*)?(?P<axis>[xyz])$", re.IGNORECASE)
_RESIDUAL = re.compile(r"^(?P<name>.*?)[\s_.:\-]*(?:residual|res|error|err)$", re.IGNORECASE)


class LayoutError(ValueError):
    pass


@dataclass
class Channel:
    label: str
    unit: str = ""
    type: str = ""


@dataclass
class PointLayout:
    names: list                          # point names, in the order of the stream
    xyz: np.ndarray                      # (points, 3) channel index of x, y, z
    residual: np.ndarray                 # (points,) channel index of the residual, -1 none
    scale_m: float                       # multiplies positions (and residuals) to metres
    channel_count: int
    unused: list = field(default_factory=list)  # labels of channels that are no axis of a point (ignored)

    def positions_m(self, sample: np.ndarray) -> np.ndarray:
        """(points, 3) [m] of one sample; NaN where the source sent NaN."""
        return np.asarray(sample, np.float64)[self.xyz] * self.scale_m

    def residuals_m(self, sample: np.ndarray) -> np.ndarray:
        s = np.asarray(sample, np.float64)
        r = np.where(self.residual >= 0, s[np.maximum(self.residual, 0)] * self.scale_m, -1.0)
        return np.where(np.isfinite(r), r, -1.0)


def _unit_scale(channels: list, axis_channels: list, unit: str | None, stream: str) -> float:
    """The positions' unit: `unit` when given, else what the axis channels state (one unit)."""
    if unit:
        if unit.lower() not in UNITS:
            raise LayoutError(f"--unit {unit}: not one of m, cm, mm")
        return UNITS[unit.lower()]
    seen = {channels[i].unit.strip().lower() for i in axis_channels if channels[i].unit.strip()}
    if not seen:
        raise LayoutError(f"stream '{stream}': its channels state no unit: give --unit m|cm|mm")
    if len(seen) > 1:
        raise LayoutError(f"stream '{stream}': channels in different units ({', '.join(sorted(seen))}): give --unit")
    (u,) = seen
    if u not in UNITS:
        bad = next(i for i in axis_channels if channels[i].unit.strip().lower() == u)
        raise LayoutError(f"stream '{stream}' channel {bad} ('{channels[bad].label}'): unit '{channels[bad].unit}' is not a length "
                          "we know (m, cm, mm): give --unit")
    return UNITS[u]


def point_layout(channels: list, stream: str, unit: str | None = None) -> PointLayout:
    """The points of a stream from its channels (labels, units, types)."""
    if not channels:
        raise LayoutError(f"stream '{stream}' has no channels")
    axes: dict = {}
    residual: dict = {}
    order: list = []
    unused = []
    for i, c in enumerate(channels):
        label = c.label.strip()
        if not label:
            raise LayoutError(f"stream '{stream}' channel {i} has no label: its points cannot be named")
        m = _AXIS.match(label)
        typed = re.match(r"^position[\s_]*([xyz])$", c.type.strip(), re.IGNORECASE)
        if m and m.group("name"):
            name, axis = m.group("name"), m.group("axis").lower()
        elif typed:
            name, axis = label, typed.group(1).lower()
        elif (r := _RESIDUAL.match(label)) and r.group("name"):
            residual.setdefault(r.group("name"), i)
            continue
        else:
            unused.append(label)
            continue
        if name not in axes:
            axes[name] = {}
            order.append(name)
        if axis in axes[name]:
            raise LayoutError(f"stream '{stream}' channel {i} ('{label}'): a second {axis} for point '{name}' "
                              f"(channel {axes[name][axis]} is its {axis})")
        axes[name][axis] = i
    if not order:
        raise LayoutError(f"stream '{stream}': no channel is a point's x, y or z (labels such as 'LASI_X'; "
                          f"the first is '{channels[0].label}')")
    for name in order:
        missing = [a for a in "xyz" if a not in axes[name]]
        if missing:
            have = ", ".join(f"{a} in channel {i}" for a, i in axes[name].items())
            raise LayoutError(f"stream '{stream}' point '{name}' has no {'/'.join(missing)} channel ({have})")
    xyz = np.array([[axes[n][a] for a in "xyz"] for n in order], np.int64)
    res = np.array([residual.get(n, -1) for n in order], np.int64)
    return PointLayout(order, xyz, res, _unit_scale(channels, sorted(xyz.ravel().tolist()), unit, stream), len(channels), unused)
