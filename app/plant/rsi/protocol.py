"""RSI datagrams: the controller's `<Rob>` in, the external system's `<Sen>` out. No I/O.

Every interpolation cycle the controller sends (tags of the config's SEND list)::

    <Rob Type="KUKA"><AIPos A1=".." … A6=".."/><EIPos E1=".." …/><Delay D="n"/>
    <IPOC>stamp</IPOC></Rob>

and expects, before its next cycle, the answer (tags of the RECEIVE list, `ethernet.py`)::

    <Sen Type="SENTYPE"><AKorr A1=".." … A6=".."/><EKorr E1=".."/><Stop>0</Stop>
    <IPOC>stamp</IPOC></Sen>

with the received `IPOC` echoed. `RobParser.parse` never raises: a datagram that is not
well-formed XML (expat, the C parser of `xml.etree`; a `DOCTYPE` or a datagram over
`MAX_DATAGRAM` bytes is refused before it), whose root is not `Rob` of `Type="KUKA"`, or that
lacks a value or has a non-finite one gives a `Refusal` naming why; the shell counts it.
Formatting is one `%` of a template made once.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from app.plant.rsi.ethernet import ARM_AXES, EthernetConfig

DECIMALS = 6
"""Decimals of every number written (mm, deg): 1e-6 is below any axis's resolution."""
MAX_DATAGRAM = 4096
"""Bytes; a `<Rob>` of the SEND list above is under 1 kB."""


class Refusal(StrEnum):
    """Why a datagram was refused (the counters' names)."""

    NOT_XML = "not_xml"
    NOT_ROB = "not_rob"
    """Well-formed, but not `<Rob Type="KUKA">` (another sender's type, a `<Sen>`)."""
    BAD_VALUES = "bad_values"
    """A needed value missing, not a number or not finite."""
    FOREIGN_ADDRESS = "foreign_address"
    """From another address than the controller's (the shell's check)."""


@dataclass(frozen=True)
class Rob:
    """One controller cycle."""

    ipoc: int
    """The cycle's stamp, echoed in the answer."""
    axes: np.ndarray
    """Actual positions (7,) in the project's order: E1 mm, A1–A6 deg."""
    delay: int
    """The controller's count of late answers (`<Delay D>`)."""


def _number(element: ET.Element | None, attribute: str) -> float:
    value = float(element.get(attribute, "nan")) if element is not None else math.nan
    if not math.isfinite(value):
        raise ValueError(attribute)
    return value


class RobParser:
    """Parses `<Rob>` datagrams (`parse` never raises)."""

    def parse(self, data: bytes) -> Rob | Refusal:
        if len(data) > MAX_DATAGRAM or b"<!" in data:  # no DOCTYPE, no entity declarations
            return Refusal.NOT_XML
        try:
            root = ET.fromstring(data)
        except ET.ParseError:
            return Refusal.NOT_XML
        if root.tag != "Rob" or root.get("Type") != "KUKA":
            return Refusal.NOT_ROB
        try:
            arm = root.find("AIPos")
            track = root.find("EIPos")
            axes = np.array([_number(track, "E1"), *(_number(arm, a) for a in ARM_AXES)])
            delay = int(root.find("Delay").get("D"))  # type: ignore[union-attr]
            ipoc = int(root.findtext("IPOC"))  # type: ignore[arg-type]
        except (ValueError, TypeError, AttributeError):
            return Refusal.BAD_VALUES
        if ipoc < 0 or delay < 0:
            return Refusal.BAD_VALUES
        return Rob(ipoc=ipoc, axes=axes, delay=delay)


class SenWriter:
    """Formats answers with the config's SENTYPE and tag names.

    Args:
        config: The controller's ETHERNET config.
    """

    def __init__(self, config: EthernetConfig) -> None:
        arm = " ".join(f'{a}="%.{DECIMALS}f"' for a in ARM_AXES)
        self._template = (
            f'<Sen Type="{config.sentype}"><{config.arm_tag} {arm}/>'
            f'<{config.track_tag} E1="%.{DECIMALS}f"/><{config.stop_tag}>%d</{config.stop_tag}>'
            "<IPOC>%d</IPOC></Sen>"
        )

    def format(self, ipoc: int, correction: np.ndarray, stop: bool) -> bytes:
        """The answer to cycle `ipoc`: `correction` (7,), E1 mm then A1–A6 deg, and the stop
        flag."""
        c = correction.tolist()
        return (self._template % (*c[1:], c[0], stop, ipoc)).encode()


@dataclass(frozen=True)
class Sen:
    """An answer as the controller reads it."""

    ipoc: int
    correction: np.ndarray
    """(7,), E1 mm then A1–A6 deg."""
    stop: bool


def parse_sen(data: bytes, config: EthernetConfig) -> Sen | Refusal:
    """The controller's side (the emulator): an answer, or why it is not one."""
    if len(data) > MAX_DATAGRAM or b"<!" in data:
        return Refusal.NOT_XML
    try:
        root = ET.fromstring(data)
    except ET.ParseError:
        return Refusal.NOT_XML
    if root.tag != "Sen" or root.get("Type") != config.sentype:
        return Refusal.NOT_ROB
    try:
        arm = root.find(config.arm_tag)
        track = root.find(config.track_tag)
        correction = np.array([_number(track, "E1"), *(_number(arm, a) for a in ARM_AXES)])
        stop = int(root.findtext(config.stop_tag, "0")) != 0
        ipoc = int(root.findtext("IPOC"))  # type: ignore[arg-type]
    except (ValueError, TypeError):
        return Refusal.BAD_VALUES
    return Sen(ipoc=ipoc, correction=correction, stop=stop)


def format_rob(ipoc: int, axes: np.ndarray, delay: int) -> bytes:
    """The controller's side (the emulator): the cycle's `<Rob>`, `axes` (7,) E1 mm, A1–A6 deg."""
    a = axes.tolist()
    arm = " ".join(f'{name}="{value:.6f}"' for name, value in zip(ARM_AXES, a[1:], strict=True))
    return (
        f'<Rob Type="KUKA"><AIPos {arm}/><EIPos E1="{a[0]:.6f}" E2="0.0" E3="0.0" E4="0.0" '
        f'E5="0.0" E6="0.0"/><Delay D="{delay}"/><IPOC>{ipoc}</IPOC></Rob>'
    ).encode()
