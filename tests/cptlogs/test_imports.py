"""``"module:attribute"`` names resolve to the object, importing the module then only."""

import pytest

from cptlogs.files import outputs
from cptlogs.imports import attribute


def test_a_name_resolves_to_the_object_of_its_module():
    assert attribute("cptlogs.files.outputs:MCAP") is outputs.MCAP


def test_a_name_of_a_missing_attribute_or_module_raises():
    with pytest.raises(AttributeError, match="NO_SUCH"):
        attribute("cptlogs.files.outputs:NO_SUCH")
    with pytest.raises(ModuleNotFoundError, match="no_such_module"):
        attribute("cptlogs.no_such_module:X")
