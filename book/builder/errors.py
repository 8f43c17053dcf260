"""The builder's one error: the build cannot go on, and the message says why."""


class BuildError(RuntimeError):
    """The build cannot go on; the message says why."""
