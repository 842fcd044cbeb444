"""Base class of every configuration table: unknown keys are errors, values are validated once."""

from pydantic import BaseModel, ConfigDict


class Config(BaseModel):
    """A validated, immutable table of a scenario file. Field docstrings carry unit and meaning."""

    model_config = ConfigDict(
        extra="forbid", frozen=True, validate_default=True, use_attribute_docstrings=True
    )
