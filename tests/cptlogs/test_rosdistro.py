"""The ROS 2 distributions named without rosbags are exactly rosbags' type stores."""

import pytest
from rosbags.typesys import Stores, get_typestore

from cptlogs.errors import IngestError
from cptlogs.rosdistro import DEFAULT_ROS2_DISTRO, ROS2_DISTROS, check_ros_distro


def test_the_distributions_are_rosbags_ros2_stores_oldest_first():
    stores = [s.value.removeprefix("ros2_") for s in Stores if s.value.startswith("ros2_")]
    assert list(ROS2_DISTROS) == stores


def test_the_default_is_a_store_with_the_common_types():
    store = get_typestore(Stores(f"ros2_{check_ros_distro(None)}"))
    assert DEFAULT_ROS2_DISTRO == "lyrical"
    for msgtype in ("std_msgs/msg/String", "nav_msgs/msg/Odometry", "rcl_interfaces/msg/Log"):
        assert msgtype in store.fielddefs


@pytest.mark.parametrize("name", ["rolling", "Humble", ""])
def test_any_other_name_is_an_error_naming_the_parameter(name):
    with pytest.raises(IngestError, match=r"expected one of dashing, .*, lyrical") as err:
        check_ros_distro(name)
    assert err.value.option == "ros_distro"
