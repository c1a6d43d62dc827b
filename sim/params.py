"""Every constant of the simulator in one frozen dataclass, with TOML loading.

Defaults are the paper's section III values where the paper gives them
(``../shared/reference/siz-m-paper.txt``), else the issue's or our own choice;
``docs/simulator.md`` lists the origin of each.  A TOML file holds any subset of
the fields at top level and the SIZ_M parameters in a ``[siz]`` table; an
unknown key is a :class:`~sim.errors.SimError`.
"""

import math
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

from cptlogs.errors import ReplayError
from cptlogs.replay.siz import SizParams
from cptlogs.tomlfile import read_toml
from sim.errors import SimError


@dataclass(frozen=True)
class SimParams:
    """Simulation parameters; units are in the names (``_mps05`` is m/√s).

    Run and area: ``dt_s`` step, ``t_max_s`` mission limit (over-time), ``spinup_s``
    flow and plume development before the vehicle starts; operating area
    ``[x_min_m, x_max_m] x [y_min_m, y_max_m]`` covered by a ``grid_n`` x ``grid_n``
    flow grid.  Flow: mean ``(mean_u_mps, mean_v_mps)``; diffusivity ``k_m2ps`` of
    ``du/dt = -(u.grad)u + K/2 lap(u)``; corner noise ``G w^2 / (s^2 + 2 zeta w s + w^2)``
    with ``noise_zeta``, ``noise_omega_radps``, ``noise_g_mps05``.  Plume: source at
    ``(source_x_m, source_y_m)`` releasing ``release_rate_hz`` filaments of
    ``filament_q`` (arbitrary amount units), centre-relative dispersion
    ``sigma_mps05``, radius ``r^2 = r0_sq_m2 + gamma_m2ps * age``; the concentration
    sum skips filaments beyond ``cutoff_radii`` radii.  Fluorometer: a first-order
    response of time constant ``sensor_tau_s`` (0: instantaneous), then volts =
    ``gain_v_m3`` x sensed concentration + white noise ``chem_noise_v``, clipped to
    ``[0, full_scale_v]``; a hit is volts > ``threshold_v``.  ADCP: white normal
    noise ``flow_dir_sigma_deg`` on the measured direction; nav: white position noise
    ``pos_sigma_m``.  Vehicle: start ``(start_x_m, start_y_m)`` heading
    ``start_heading_deg`` (compass); its state is the body heading and the speed
    through the water: first-order water speed with ``speed_tau_s`` up to
    ``max_speed_mps``, heading rate ``heading_gain_ps`` x error limited to the
    guidance's ``max_turn_rate_dps`` and never above the vehicle's
    ``hard_turn_rate_dps``; ``speed_over_ground`` makes the behaviours' commands
    courses and speeds over the ground, which the guidance realises by crabbing
    into the measured current (:mod:`sim.vehicle`).  Behaviours: speeds
    ``find/maintain/reacquire/return_speed_mps``;
    Find-Plume lawn-mower legs between ``find_y_min_m`` and ``find_y_max_m`` stepping
    ``find_step_m`` up-flow; Track-In/Out offsets ``track_in_offset_deg``,
    ``track_out_offset_deg``; ``lam_s`` without a hit ends Maintain-Plume (an LCDP);
    cloverleaf leaves of ``d_leaf_m`` at ``leaf_angle_deg`` either side of up-flow
    (and of down-flow when ``leaves`` is 4, not 2), sub-goals reached within
    ``subgoal_radius_m``; Reacquire-Plume gives
    up after ``reacquire_timeout_s`` (back to Find-Plume); the run ends within
    ``arrive_radius_m`` of the start after a declaration.  Logging: nav written at
    ``nav_rate_hz`` and flow at ``flow_rate_hz`` (plus the samples the replay needs,
    see ``docs/simulator.md``); chem at every step.  ``siz``: the SIZ_M parameters.
    """

    dt_s: float = 0.01
    t_max_s: float = 1000.0
    spinup_s: float = 120.0
    x_min_m: float = 0.0
    x_max_m: float = 100.0
    y_min_m: float = -50.0
    y_max_m: float = 50.0
    grid_n: int = 21
    mean_u_mps: float = 1.0
    mean_v_mps: float = 0.0
    k_m2ps: float = 10.0
    noise_zeta: float = 0.1
    noise_omega_radps: float = 0.2
    noise_g_mps05: float = 0.9
    source_x_m: float = 20.0
    source_y_m: float = 0.0
    release_rate_hz: float = 5.0
    filament_q: float = 1.0
    sigma_mps05: float = 0.2
    r0_sq_m2: float = 0.001
    gamma_m2ps: float = 0.001
    cutoff_radii: float = 8.0
    sensor_tau_s: float = 0.0
    gain_v_m3: float = 1.0
    full_scale_v: float = 5.0
    threshold_v: float = 0.2
    chem_noise_v: float = 0.02
    flow_dir_sigma_deg: float = 5.0
    pos_sigma_m: float = 0.0
    start_x_m: float = 80.0
    start_y_m: float = -30.0
    start_heading_deg: float = 0.0
    max_speed_mps: float = 2.6
    speed_tau_s: float = 1.0
    max_turn_rate_dps: float = 10.0
    hard_turn_rate_dps: float = 15.0
    heading_gain_ps: float = 1.0
    speed_over_ground: bool = True
    find_speed_mps: float = 2.0
    maintain_speed_mps: float = 1.0
    reacquire_speed_mps: float = 1.4
    return_speed_mps: float = 2.0
    find_y_min_m: float = -45.0
    find_y_max_m: float = 45.0
    find_step_m: float = 10.0
    track_in_offset_deg: float = 20.0
    track_out_offset_deg: float = 80.0
    lam_s: float = 5.0
    d_leaf_m: float = 15.0
    leaf_angle_deg: float = 45.0
    leaves: int = 4
    subgoal_radius_m: float = 0.5
    reacquire_timeout_s: float = 120.0
    arrive_radius_m: float = 3.0
    nav_rate_hz: float = 10.0
    flow_rate_hz: float = 1.0
    siz: SizParams = field(default_factory=SizParams)

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "siz":
                if not isinstance(value, SizParams):
                    raise SimError(f"siz must be a SizParams, got {value!r}")
            elif f.name == "grid_n":
                if isinstance(value, bool) or not isinstance(value, int) or value < 3:
                    raise SimError(f"grid_n must be an integer >= 3, got {value!r}")
            elif f.name == "speed_over_ground":
                if not isinstance(value, bool):
                    raise SimError(f"speed_over_ground must be true or false, got {value!r}")
            elif f.name == "leaves":
                if value not in (2, 4) or isinstance(value, bool):
                    raise SimError(f"leaves must be 2 (up-flow leaves) or 4, got {value!r}")
            elif (isinstance(value, bool) or not isinstance(value, int | float)
                  or not math.isfinite(value)):
                raise SimError(f"{f.name} must be a finite number, got {value!r}")
        self._check_ranges()

    def _check_ranges(self) -> None:
        positive = ("dt_s", "t_max_s", "k_m2ps", "noise_omega_radps", "release_rate_hz",
                    "filament_q", "r0_sq_m2", "gain_v_m3", "full_scale_v", "cutoff_radii",
                    "max_speed_mps", "speed_tau_s", "max_turn_rate_dps", "heading_gain_ps",
                    "find_step_m", "d_leaf_m", "subgoal_radius_m", "reacquire_timeout_s",
                    "arrive_radius_m", "nav_rate_hz", "flow_rate_hz", "lam_s",
                    "hard_turn_rate_dps")
        non_negative = ("spinup_s", "noise_zeta", "noise_g_mps05", "sigma_mps05", "gamma_m2ps",
                        "threshold_v", "chem_noise_v", "flow_dir_sigma_deg", "pos_sigma_m",
                        "sensor_tau_s")
        for name in positive:
            if getattr(self, name) <= 0:
                raise SimError(f"{name} must be > 0, got {getattr(self, name)!r}")
        for name in non_negative:
            if getattr(self, name) < 0:
                raise SimError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if not (self.x_min_m < self.x_max_m and self.y_min_m < self.y_max_m):
            raise SimError("the operating area needs x_min_m < x_max_m and y_min_m < y_max_m")
        for name in ("find_speed_mps", "maintain_speed_mps", "reacquire_speed_mps",
                     "return_speed_mps"):
            if not 0 < getattr(self, name) <= self.max_speed_mps:
                raise SimError(f"{name} must be in (0, max_speed_mps = {self.max_speed_mps}], "
                               f"got {getattr(self, name)!r}")
        for name in ("source", "start"):
            x, y = getattr(self, f"{name}_x_m"), getattr(self, f"{name}_y_m")
            if not (self.x_min_m <= x <= self.x_max_m and self.y_min_m <= y <= self.y_max_m):
                raise SimError(f"the {name} ({x}, {y}) m lies outside the operating area")
        if abs(self.lam_s / self.dt_s - self.lam_steps) > 1e-6:
            raise SimError(f"lam_s ({self.lam_s}) must be a whole number of steps dt_s")
        if self.dt_s > self.stable_dt_s:
            raise SimError(f"dt_s = {self.dt_s} s exceeds the flow grid's explicit stability "
                           f"limit {self.stable_dt_s:.3g} s: use a smaller step")

    @property
    def lam_steps(self) -> int:
        """``lam_s`` in steps."""
        return round(self.lam_s / self.dt_s)

    @property
    def grid_dx_m(self) -> float:
        """Grid spacing along x (m)."""
        return (self.x_max_m - self.x_min_m) / (self.grid_n - 1)

    @property
    def grid_dy_m(self) -> float:
        """Grid spacing along y (m)."""
        return (self.y_max_m - self.y_min_m) / (self.grid_n - 1)

    @property
    def stable_dt_s(self) -> float:
        """Largest step for which the explicit flow update is stable (diffusion and CFL).

        Diffusion: ``dt <= h^2 / (4 K/2)``; advection: ``dt <= h / (2 |u|)`` with a
        margin for the noise, ``|u| = mean speed + 4 G sqrt(w / (4 zeta))``.
        """
        h = min(self.grid_dx_m, self.grid_dy_m)
        diffusion = h * h / (2.0 * self.k_m2ps)
        spread = 4.0 * self.noise_g_mps05 * math.sqrt(
            self.noise_omega_radps / (4.0 * max(self.noise_zeta, 1e-9)))
        speed = math.hypot(self.mean_u_mps, self.mean_v_mps) + spread
        return min(diffusion, h / (2.0 * speed)) if speed > 0 else diffusion

    def to_json(self) -> dict[str, Any]:
        """Every parameter as a JSON object (``siz`` nested), as stored in ``mission.json``."""
        return asdict(self)


def params_from_dict(doc: dict[str, Any], where: str = "parameters") -> SimParams:
    """:class:`SimParams` from a mapping like the TOML file's; unknown keys are errors."""
    known = {f.name for f in fields(SimParams)}
    unknown = sorted(set(doc) - known)
    if unknown:
        raise SimError(f"{where}: unknown key(s) {unknown}; known keys are listed in "
                       "docs/simulator.md")
    values = dict(doc)
    if "siz" in values:
        values["siz"] = _siz_from(values["siz"], where)
    for name in ("grid_n", "leaves"):
        if isinstance(values.get(name), float) and values[name].is_integer():
            values[name] = int(values[name])
    return SimParams(**values)


def _siz_from(doc: Any, where: str) -> SizParams:
    if not isinstance(doc, dict):
        raise SimError(f"{where}: siz must be a table, got {doc!r}")
    known = {f.name for f in fields(SizParams)}
    unknown = sorted(set(doc) - known)
    if unknown:
        raise SimError(f"{where}: unknown key(s) {unknown} in [siz]; known: {sorted(known)}")
    try:
        return SizParams(**doc)
    except ReplayError as err:
        raise SimError(f"{where} [siz]: {err}") from err


def load_params(path: Path | str) -> SimParams:
    """Read :class:`SimParams` from a TOML file; raises :class:`SimError` naming the bad key."""
    return params_from_dict(read_toml(path, "simulation parameters", SimError), str(path))

