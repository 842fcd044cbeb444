"""Physical constants shared by every part (one place for each fact)."""

G0 = 9.80665
"""Standard gravity, m/s² (the value JSBSim and the robot model use too)."""
