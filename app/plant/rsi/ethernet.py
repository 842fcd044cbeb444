"""The controller's ETHERNET config file: what the bridge reads from it, checked once, so that a
site's own tag names work. On the controller it lives in
`C:\\KRC\\ROBOTER\\Config\\User\\Common\\SensorInterface` (robot/rsi/README.md).

The file (KUKA's format, robot/rsi/rsi_ethernet.xml) is `ROOT` with

- `CONFIG`: `IP_NUMBER` and `PORT` (where the controller sends, the bridge's `listen`),
  `SENTYPE` (the `Type` of the answers, `<Sen Type="…">`), `ONLYSEND` (must be `FALSE`: the
  controller must expect answers);
- `SEND/ELEMENTS`: the controller's own values it sends; the bridge needs `DEF_AIPos`,
  `DEF_EIPos` and `DEF_Delay` (`<AIPos A1=…>`, `<EIPos E1=…>`, `<Delay D=…>`);
- `RECEIVE/ELEMENTS`: what it reads from the answers. `TAG="X.Y"` is attribute Y of element X,
  `TAG="X"` the text of element X. The bridge needs the six axis corrections (one element with
  attributes A1–A6, KUKA's example names it `AK`, ours `AKorr`), the track's (one element with
  attribute E1: `EK`, `EKorr`) and one `BOOL` tag, the stop flag. Every correction must have
  `HOLDON="1"`: with absolute corrections a late answer must keep the last value, never reset it
  to zero (that would command the pose at RSI start in one cycle).
"""

from __future__ import annotations

import ipaddress
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from app.errors import ConfigError

NEEDED_SEND = ("DEF_AIPos", "DEF_EIPos", "DEF_Delay")
ARM_AXES = ("A1", "A2", "A3", "A4", "A5", "A6")


@dataclass(frozen=True)
class EthernetConfig:
    """What the bridge and the emulator need of the ETHERNET config file."""

    path: Path
    ip: str
    """`IP_NUMBER`: the external system's address (the bridge's)."""
    port: int
    """`PORT`: the external system's UDP port."""
    sentype: str
    """`SENTYPE`: the `Type` attribute of every answer."""
    arm_tag: str
    """The element whose attributes A1–A6 carry the arm's corrections (`AKorr`, `AK`)."""
    track_tag: str
    """The element whose attribute E1 carries the track's correction (`EKorr`, `EK`)."""
    stop_tag: str
    """The element whose text is the stop flag (0 or 1)."""


def read_ethernet_config(path: Path | str) -> EthernetConfig:
    """Read and check `path`.

    Raises:
        ConfigError: one line naming the file, the element and what is wrong.
    """
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as err:
        raise ConfigError(f"{path}: not a readable ETHERNET config file ({err})") from None
    if root.tag != "ROOT":
        raise ConfigError(f"{path}: root element {root.tag!r}, expected 'ROOT'")

    def text(name: str) -> str:
        value = (root.findtext(f"CONFIG/{name}") or "").strip()
        if not value:
            raise ConfigError(f"{path}: CONFIG/{name} is missing or empty")
        return value

    ip = text("IP_NUMBER")
    try:
        ipaddress.ip_address(ip)
    except ValueError:
        raise ConfigError(f"{path}: CONFIG/IP_NUMBER = {ip!r}: not an IP address") from None
    port_text = text("PORT")
    if not port_text.isdigit() or not 0 < int(port_text) < 65536:
        raise ConfigError(f"{path}: CONFIG/PORT = {port_text!r}: not a port (1…65535)")
    sentype = text("SENTYPE")
    if not sentype.replace("_", "").isalnum():
        raise ConfigError(f"{path}: CONFIG/SENTYPE = {sentype!r}: letters, digits and _ only")
    if text("ONLYSEND").upper() != "FALSE":
        raise ConfigError(
            f"{path}: CONFIG/ONLYSEND must be FALSE (the controller must read answers)"
        )
    sent = {e.get("TAG", "") for e in root.iterfind("SEND/ELEMENTS/ELEMENT")}
    for tag in NEEDED_SEND:
        if tag not in sent:
            raise ConfigError(f"{path}: SEND has no ELEMENT TAG={tag!r} (needed: {NEEDED_SEND})")
    arm, track, stops = {}, {}, []
    for element in root.iterfind("RECEIVE/ELEMENTS/ELEMENT"):
        tag, kind = element.get("TAG", ""), element.get("TYPE", "").upper()
        name, _, attribute = tag.partition(".")
        if kind == "BOOL" and not attribute:
            stops.append(name)
            continue
        if kind != "DOUBLE" or attribute not in (*ARM_AXES, "E1"):
            continue
        if element.get("HOLDON") != "1":
            raise ConfigError(f'{path}: RECEIVE ELEMENT TAG={tag!r} needs HOLDON="1" (module doc)')
        (track if attribute == "E1" else arm)[attribute] = name
    if sorted(arm) != list(ARM_AXES) or len(set(arm.values())) != 1:
        raise ConfigError(
            f"{path}: RECEIVE must have DOUBLE tags X.A1 … X.A6 of one element X; found {arm}"
        )
    if len(track) != 1:
        raise ConfigError(f"{path}: RECEIVE has no DOUBLE tag X.E1 (the track's correction)")
    if len(stops) != 1:
        raise ConfigError(f"{path}: RECEIVE must have one BOOL tag (the stop flag); found {stops}")
    return EthernetConfig(path=path, ip=ip, port=int(port_text), sentype=sentype,
                          arm_tag=arm["A1"], track_tag=track["E1"], stop_tag=stops[0])  # fmt: skip
