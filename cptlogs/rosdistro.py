"""The ROS 2 distributions whose standard message types decode a bag that stores none.

Older ROS 2 recorders (sqlite3 storage before rosbag2 schema 4) wrote no message
definitions into the bag: a reader needs the standard types of the distribution that
recorded it.  rosbags ships them (``rosbags.typesys.Stores``); this module names them
without importing rosbags, so the command line lists them in its help at no cost.
"""

from cptlogs.errors import IngestError

ROS2_DISTROS = ("dashing", "eloquent", "foxy", "galactic", "humble", "iron", "jazzy",
                "kilted", "lyrical")
"""The ROS 2 distributions of rosbags' type stores, oldest first."""
DEFAULT_ROS2_DISTRO = "lyrical"
"""The one assumed unless told: Lyrical Luth (May 2026), the current long-term-support
release (Humble and Jazzy are the earlier LTS releases still supported)."""


def check_ros_distro(name: str | None) -> str:
    """``name`` checked against :data:`ROS2_DISTROS`; ``None`` is the default.

    Raises :class:`IngestError` naming the parameter ``ros_distro`` for anything else.
    """
    if name is None:
        return DEFAULT_ROS2_DISTRO
    if name not in ROS2_DISTROS:
        raise IngestError(f"ROS 2 distribution {name!r} is unknown: expected one of "
                          f"{', '.join(ROS2_DISTROS)}", option="ros_distro")
    return name
