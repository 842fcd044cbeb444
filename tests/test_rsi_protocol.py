"""`<Rob>` parsing and `<Sen>` writing: round trips, and every bad datagram refused, not raised."""

from __future__ import annotations

import numpy as np
import pytest

from app.plant.rsi.ethernet import read_ethernet_config
from app.plant.rsi.protocol import Refusal, Rob, RobParser, Sen, SenWriter, format_rob, parse_sen
from app.scenario import REPO

CONFIG = read_ethernet_config(REPO / "robot/rsi/rsi_ethernet.xml")
AXES = np.array([1234.5, 10.0, -60.0, 90.0, -5.5, -30.0, 179.25])


def test_rob_round_trip() -> None:
    rob = RobParser().parse(format_rob(4711, AXES, 3))
    assert isinstance(rob, Rob) and (rob.ipoc, rob.delay) == (4711, 3)
    np.testing.assert_allclose(rob.axes, AXES)


def test_a_kuka_style_datagram_with_more_tags_parses() -> None:
    data = (
        b'<Rob Type="KUKA">\r\n<RIst X="1.0" Y="2.0" Z="3.0" A="0.0" B="0.0" C="0.0"/>'
        b'<AIPos A1="1.0" A2="-90.0" A3="90.0" A4="0.0" A5="0.5" A6="-2.0"/>'
        b'<ASPos A1="1.0" A2="-90.0" A3="90.0" A4="0.0" A5="0.5" A6="-2.0"/>'
        b'<EIPos E1="-200.0" E2="0" E3="0" E4="0" E5="0" E6="0"/>'
        b'<Delay D="0"/><IPOC>123645634563</IPOC></Rob>'
    )
    rob = RobParser().parse(data)
    assert isinstance(rob, Rob) and rob.ipoc == 123645634563
    np.testing.assert_allclose(rob.axes, [-200.0, 1.0, -90.0, 90.0, 0.0, 0.5, -2.0])


def test_sen_round_trip_echoes_the_ipoc() -> None:
    data = SenWriter(CONFIG).format(99, AXES, True)
    assert data.startswith(b'<Sen Type="RMS"><AKorr A1=') and b"<IPOC>99</IPOC>" in data
    sen = parse_sen(data, CONFIG)
    assert isinstance(sen, Sen) and sen.ipoc == 99 and sen.stop
    np.testing.assert_allclose(sen.correction, AXES, atol=1e-6)


GOOD = format_rob(1, AXES, 0)


@pytest.mark.parametrize(
    ("data", "why"),
    [
        (b"", Refusal.NOT_XML),
        (b"\x00\xff garbage", Refusal.NOT_XML),
        (GOOD[:-3], Refusal.NOT_XML),
        (b'<!DOCTYPE r [<!ENTITY a "aaaa">]>' + GOOD, Refusal.NOT_XML),
        (GOOD + b" " * 5000, Refusal.NOT_XML),
        (GOOD.replace(b'Type="KUKA"', b'Type="ImFree"'), Refusal.NOT_ROB),
        (SenWriter(CONFIG).format(1, AXES, False), Refusal.NOT_ROB),
        (GOOD.replace(b'A3="90.000000"', b'A3="nan"'), Refusal.BAD_VALUES),
        (GOOD.replace(b'A3="90.000000"', b'A3="inf"'), Refusal.BAD_VALUES),
        (GOOD.replace(b'A3="90.000000"', b'A3="ninety"'), Refusal.BAD_VALUES),
        (GOOD.replace(b'A6="179.250000"', b""), Refusal.BAD_VALUES),
        (GOOD.replace(b'E1="1234.500000"', b""), Refusal.BAD_VALUES),
        (GOOD.replace(b"<IPOC>1</IPOC>", b""), Refusal.BAD_VALUES),
        (GOOD.replace(b"<IPOC>1</IPOC>", b"<IPOC>-4</IPOC>"), Refusal.BAD_VALUES),
        (GOOD.replace(b'<Delay D="0"/>', b""), Refusal.BAD_VALUES),
    ],
)
def test_bad_datagrams_are_refused_with_a_reason(data: bytes, why: Refusal) -> None:
    assert RobParser().parse(data) is why
