"""The error every config check raises (its own module: planning and the checks both need it)."""


class ConfigError(ValueError):
    """A config value that the schema accepts but the run cannot use."""


def one_line(err: BaseException) -> str:
    """An exception as one line: its message (white space folded), else its type's name."""
    return " ".join(str(err).split()) or type(err).__name__
