"""Units, CF standard names and angle conventions of the dataset's quantities.

One :class:`Quantity` per physical quantity a column (or a derived value) holds:
its UDUNITS unit text, its CF standard name when CF has one, its angle
convention when it is an angle, and the description ``docs/dataset.md`` gives.
``dataset.schema`` names the quantity of each column; the Parquet writer puts
:meth:`Quantity.metadata` into each Arrow field (keys :data:`UNIT_KEY`,
:data:`STANDARD_NAME_KEY`, :data:`CONVENTION_KEY`, :data:`DESCRIPTION_KEY`),
and exporters (NetCDF-CF) take the same names from here.
"""

from dataclasses import dataclass

#: The Arrow field metadata key of the unit.
UNIT_KEY = "unit"
#: The Arrow field metadata key of the CF standard name.
STANDARD_NAME_KEY = "standard_name"
#: The Arrow field metadata key of the angle convention.
CONVENTION_KEY = "angle_convention"
#: The Arrow field metadata key of the description.
DESCRIPTION_KEY = "description"
CHEM_UNITS = "chem.units"
"""The unit text of the chemical value: the mission's own ``chem.units`` (mission.json)."""


@dataclass(frozen=True)
class Quantity:
    """One quantity: ``unit`` (UDUNITS text), CF ``standard_name`` (None when CF has none),
    ``convention`` of an angle (None otherwise) and a one-line ``description``."""

    unit: str
    standard_name: str | None
    description: str
    convention: str | None = None

    def metadata(self, chem_units: str | None = None) -> dict[bytes, bytes]:
        """The Arrow field metadata of a column of this quantity.

        ``chem_units`` replaces the placeholder unit :data:`CHEM_UNITS`.
        """
        unit = chem_units if self.unit == CHEM_UNITS and chem_units else self.unit
        pairs = {UNIT_KEY: unit, STANDARD_NAME_KEY: self.standard_name,
                 CONVENTION_KEY: self.convention, DESCRIPTION_KEY: self.description}
        return {k.encode(): v.encode() for k, v in pairs.items() if v is not None}


COMPASS_TOWARD = "degrees clockwise from true north, [0, 360), the direction flowed toward"
COMPASS = "degrees clockwise from true north, [0, 360)"

TIME = Quantity("ns since 1970-01-01T00:00:00Z", "time", "UTC, nanoseconds")
X = Quantity("m", "projection_x_coordinate", "metres east of the origin")
Y = Quantity("m", "projection_y_coordinate", "metres north of the origin")
LATITUDE = Quantity("degrees_north", "latitude", "degrees WGS84")
LONGITUDE = Quantity("degrees_east", "longitude", "degrees WGS84")
DEPTH = Quantity("m", "depth", "metres below the surface")
ALTITUDE = Quantity("m", "height_above_sea_floor", "metres above the bottom")
HEADING = Quantity("degree", "platform_orientation", COMPASS, convention=COMPASS)
SPEED = Quantity("m s-1", None, "metres per second, as the log reports it: through water "
                 "or over ground (so no CF name)")
EAST = Quantity("m s-1", "eastward_sea_water_velocity", "earth-frame water velocity east, m/s")
NORTH = Quantity("m s-1", "northward_sea_water_velocity",
                 "earth-frame water velocity north, m/s")
UP = Quantity("m s-1", "upward_sea_water_velocity", "earth-frame water velocity up, m/s")
CHEM_VALUE = Quantity(CHEM_UNITS, None, "sensor output in chem.units (default volts)")
MODE = Quantity("1", None, "the vehicle's own behaviour name")
CELL = Quantity("1", None, "1-based depth cell, 1 nearest the transducer")
RANGE = Quantity("m", None, "metres from the transducer to the cell centre along the "
                 "instrument axis")
REFERENCE = Quantity("1", None, "what the platform's motion was taken from: bottom-track, "
                     "gps or none (null: not an ADCP's velocity)")
GOOD = Quantity("1", None, "the cell passed every quality screen")
USED = Quantity("1", None, "the cell is in this time's flow row")
FLOW_DIRECTION = Quantity("degree", "sea_water_velocity_to_direction", COMPASS_TOWARD,
                          convention=COMPASS_TOWARD)
"""Derived, never stored: ``Mission.flow_polar()`` ``direction_deg``."""
FLOW_SPEED = Quantity("m s-1", "sea_water_speed", "water speed, m/s")
"""Derived, never stored: ``Mission.flow_polar()`` ``speed_mps``."""
