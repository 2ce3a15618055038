"""The error every config check raises (its own module: planning and the checks both need it)."""


class ConfigError(ValueError):
    """A config value that the schema accepts but the run cannot use."""
