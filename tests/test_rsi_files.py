"""The controller-side files of robot/rsi/ agree with each other and with the robot's limits."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np

from app.plant.rsi.ethernet import read_ethernet_config
from app.robot import load_robot
from app.scenario import REPO

RSI = REPO / "robot/rsi"
NS = {"d": "RsiDriver"}


def _objects() -> dict[str, dict[str, str]]:
    root = ET.parse(RSI / "rms_rsi.rsix").getroot()
    return {
        o.get("ObjType"): {
            p.get("Name"): p.get("ParamValue") for p in o.iterfind(".//d:Parameter", NS)
        }
        for o in root.iterfind(".//d:RsiObject", NS)
    }


def test_the_correction_window_is_the_robots_range_about_home() -> None:
    robot = load_robot()
    lo = robot.limits.q_min - robot.q_home
    hi = robot.limits.q_max - robot.q_home
    objects = _objects()
    arm, track, monitor = objects["AxisCorr"], objects["AxisCorrExt"], objects["AxisCorrMon"]
    for i in range(1, 7):
        assert float(arm[f"LowerLimA{i}"]) == round(np.degrees(lo[i]), 3)
        assert float(arm[f"UpperLimA{i}"]) == round(np.degrees(hi[i]), 3)
        assert float(monitor[f"MaxA{i}"]) == max(-float(arm[f"LowerLimA{i}"]),
                                                 float(arm[f"UpperLimA{i}"]))  # fmt: skip
    assert float(track["LowerLimE1"]) == round(1000 * lo[0], 3)
    assert float(track["UpperLimE1"]) == round(1000 * hi[0], 3)


def test_the_files_name_each_other() -> None:
    objects = _objects()
    config = RSI / objects["Ethernet"]["ConfigFile"]
    assert read_ethernet_config(config).sentype
    assert int(objects["Ethernet"]["Timeout"]) == 100
    krl = (RSI / "rms_rsi.src").read_text()
    assert re.search(r'RSI_CREATE\("rms_rsi\.rsix"', krl)
    for call in ("RSI_ON(#ABSOLUTE, #IPO_FAST)", "RSI_MOVECORR()", "RSI_OFF()"):
        assert call in krl
