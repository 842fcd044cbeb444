"""The KUKA RSI bridge (`plant.kind = "rsi"`): the plant service as the external system of a KR C4
controller's Robot Sensor Interface, over UDP (docs/rsi.md).

Pure cores, no I/O: `joints.py` (model axes ↔ KUKA axes), `ethernet.py` (the controller's
ETHERNET config file), `protocol.py` (`<Rob>` in, `<Sen>` out), `limits.py` (every correction
inside the robot's limits and the AXISCORR window), `emulator.py` (the project's own controller
emulator's per-cycle model). Shells: `emulator_process.py` (`rms rsi-emulator`).
"""
