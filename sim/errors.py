"""The simulator's input error: bad parameters or a bad parameter file."""

from cptlogs.errors import CptlogsError


class SimError(CptlogsError):
    """Simulation parameters (or their TOML file) are invalid; the message names the key."""
