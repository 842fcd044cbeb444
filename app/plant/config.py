"""Plant parameters (`[plant]` table of a scenario)."""

from pydantic import Field

from app.config import Config


class PlantConfig(Config):
    timestep_s: float = Field(0.001, gt=0.0, le=0.001)
    """MuJoCo integration step, s (1 ms or finer; an integer fraction of the sample time)."""
