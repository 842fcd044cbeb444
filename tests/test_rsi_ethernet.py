"""The ETHERNET config reader: our file, a site's own tag names, one-line errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.errors import ConfigError
from app.plant.rsi.ethernet import read_ethernet_config
from app.scenario import REPO

OURS = REPO / "robot/rsi/rsi_ethernet.xml"


def _variant(tmp_path: Path, old: str, new: str) -> Path:
    text = OURS.read_text()
    assert old in text
    path = tmp_path / "site.xml"
    path.write_text(text.replace(old, new))
    return path


def test_our_file_reads() -> None:
    config = read_ethernet_config(OURS)
    assert (config.sentype, config.arm_tag, config.track_tag, config.stop_tag) == (
        "RMS", "AKorr", "EKorr", "Stop")  # fmt: skip
    assert (config.ip, config.port) == ("127.0.0.1", 49152)


def test_a_sites_own_names_are_read(tmp_path: Path) -> None:
    path = _variant(tmp_path, "AKorr.", "AK.")
    path.write_text(
        path.read_text().replace("EKorr.", "EK.").replace('"Stop"', '"Halt"')
        .replace(">RMS<", ">ImFree<")
    )  # fmt: skip
    config = read_ethernet_config(path)
    assert (config.sentype, config.arm_tag, config.track_tag, config.stop_tag) == (
        "ImFree", "AK", "EK", "Halt")  # fmt: skip


@pytest.mark.parametrize(
    ("old", "new", "says"),
    [
        ("<ONLYSEND>FALSE", "<ONLYSEND>TRUE", "ONLYSEND"),
        (
            'TAG="AKorr.A4" TYPE="DOUBLE" INDX="4" HOLDON="1"',
            'TAG="AKorr.A4" TYPE="DOUBLE"',
            "HOLDON",
        ),
        ('TAG="AKorr.A6"', 'TAG="AK.A6"', "A1 … X.A6"),
        ('TAG="EKorr.E1"', 'TAG="EKorr.X"', "E1"),
        ('TAG="Stop" TYPE="BOOL"', 'TAG="Stop" TYPE="LONG"', "BOOL"),
        ("DEF_Delay", "DEF_Tech", "DEF_Delay"),
        ("<PORT>49152", "<PORT>70000", "PORT"),
        ("<IP_NUMBER>127.0.0.1", "<IP_NUMBER>kuka", "IP_NUMBER"),
        ("</ROOT>", "", "not a readable"),
    ],
)
def test_an_unusable_file_is_one_line_naming_it(tmp_path: Path, old: str, new: str,
                                                says: str) -> None:  # fmt: skip
    path = _variant(tmp_path, old, new)
    with pytest.raises(ConfigError) as err:
        read_ethernet_config(path)
    message = str(err.value)
    assert str(path) in message and says in message and "\n" not in message
    assert err.value.exit_status == 2
