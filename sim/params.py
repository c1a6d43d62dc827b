"""Every constant of the simulator in one frozen dataclass, with TOML loading.

Defaults are the paper's section III values where the paper gives them
(the SIZ_M paper, ``docs/simulator.md``), else Farrell 2002's and Li 2006's as summarised,
our own choice, or calibrated on training seeds by :mod:`cptlogs.sim.calibrate`; the comment on
each field and ``docs/simulator.md`` give the origin.  A TOML file holds any subset of
the fields at top level, the SIZ_M parameters in a ``[siz]`` table and the
parameters of another declarer in ``[declarer_params]``; an unknown key is a
:class:`~cptlogs.sim.errors.SimError`.
"""

import math
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from cptlogs.errors import ReplayError
from cptlogs.files.textfiles import read_toml
from cptlogs.replay.method import Method
from cptlogs.replay.methods import DEFAULT_METHOD, get_method
from cptlogs.replay.siz import SizParams
from cptlogs.sim.errors import SimError

MAX_STEPS = 2_000_000
"""Most steps of one run, spin-up included (``(spinup_s + t_max_s) / dt_s``): the record
of every mission step is held in memory, about 80 bytes a step (160 MB at the limit)."""
MAX_FILAMENTS = 50_000
"""Most filaments alive at once, estimated as ``release_rate_hz`` x their lifetime
(:attr:`SimParams.filament_lifetime_s`): each step moves every one of them."""
MAX_FILAMENT_STEPS = 2_000_000_000
"""Most filament moves in one run (steps x filaments alive): about a minute of CPU (a move,
with its share of the concentration sum, took 34 ns on the project's machine)."""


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
    ``pos_sigma_m`` plus a navigation error, per axis a first-order Gauss-Markov process of
    stationary std ``nav_drift_sigma_m`` (0: none) and correlation time ``nav_drift_tau_s``.
    Vehicle: start ``(start_x_m, start_y_m)`` heading
    ``start_heading_deg`` (compass); its state is the body heading and the speed
    through the water: first-order water speed with ``speed_tau_s`` up to
    ``max_speed_mps``, heading rate ``heading_gain_ps`` x error limited to the
    guidance's ``max_turn_rate_dps`` and never above the vehicle's
    ``hard_turn_rate_dps``; ``speed_over_ground`` makes the behaviours' commands
    courses and speeds over the ground, which the guidance realises by crabbing
    into the measured current (:mod:`cptlogs.sim.vehicle`).  Behaviours: speeds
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
    see ``docs/simulator.md``); chem at every step.  Declaration: ``declarer``, the
    method the vehicle flies online (``cptlogs.replay.methods``); ``siz``: the SIZ_M
    parameters (``siz_m``'s, its ``lam_s`` and ``threshold`` being ``lam_s`` and
    ``threshold_v``); ``declarer_params``: parameters of the declarer over those
    (:meth:`declarer_spec`).
    """

    dt_s: float = 0.01  # paper §III
    t_max_s: float = 1000.0  # paper §III
    spinup_s: float = 120.0  # ours
    x_min_m: float = 0.0  # paper §III (OpArea)
    x_max_m: float = 100.0  # paper §III
    y_min_m: float = -50.0  # paper §III
    y_max_m: float = 50.0  # paper §III
    grid_n: int = 21  # Farrell 2002 facts (5 m nodes)
    mean_u_mps: float = 1.0  # paper §III (1 m/s)
    mean_v_mps: float = 0.0  # Farrell 2002 facts ([1, 0])
    k_m2ps: float = 10.0  # Farrell 2002 facts (range 1-30; PomPy's 10)
    noise_zeta: float = 0.1  # Farrell 2002 facts (large meander)
    noise_omega_radps: float = 0.2  # Farrell 2002 facts (large meander)
    noise_g_mps05: float = 0.6  # calibrated, cptlogs.sim.calibrate flow stage; kept on 2000-2059
    source_x_m: float = 20.0  # paper §III
    source_y_m: float = 0.0  # paper §III
    release_rate_hz: float = 5.0  # paper §III
    filament_q: float = 1.0  # ours (arbitrary units)
    sigma_mps05: float = 0.2  # Farrell 2002 facts (2 per sqrt Hz at 10 ms)
    r0_sq_m2: float = 0.001  # Farrell 2002 facts
    gamma_m2ps: float = 0.003  # calibrated, plume stage; kept on seeds 2400-2423
    cutoff_radii: float = 8.0  # ours (speed; exact to 1e-14)
    sensor_tau_s: float = 0.05  # calibrated, approach stage; kept on 2600-2719 (Farrell eq. 24)
    gain_v_m3: float = 0.1  # calibrated, intermittency stage; kept on seeds 2100-2299
    full_scale_v: float = 5.0  # paper §II.B (0.2 V = 4 %)
    threshold_v: float = 0.2  # paper §II.B
    chem_noise_v: float = 0.02  # ours
    flow_dir_sigma_deg: float = 5.0  # ours (paper: white normal noise)
    pos_sigma_m: float = 0.0  # ours (exact nav)
    nav_drift_sigma_m: float = 0.0  # ours: off (docs/simulator.md, navigation error)
    nav_drift_tau_s: float = 1000.0  # ours (a nearly constant offset over a run)
    start_x_m: float = 80.0  # paper §III
    start_y_m: float = -30.0  # paper §III
    start_heading_deg: float = 0.0  # ours
    max_speed_mps: float = 2.6  # paper §IV
    speed_tau_s: float = 1.0  # ours
    max_turn_rate_dps: float = 10.0  # paper §IV (guidance)
    hard_turn_rate_dps: float = 15.0  # paper §IV (vehicle)
    heading_gain_ps: float = 1.0  # ours
    speed_over_ground: bool = True  # ours (docs/simulator.md: why)
    find_speed_mps: float = 2.0  # paper §III
    maintain_speed_mps: float = 1.0  # paper §III
    reacquire_speed_mps: float = 1.4  # paper §III
    return_speed_mps: float = 2.0  # ours
    find_y_min_m: float = -45.0  # ours
    find_y_max_m: float = 45.0  # ours
    find_step_m: float = 10.0  # ours
    track_in_offset_deg: float = 20.0  # calibrated, approach stage; kept on seeds 2600-2719
    track_out_offset_deg: float = 80.0  # calibrated, behaviour stage; kept on seeds 2450-2569
    lam_s: float = SizParams.lam_s  # paper §V (5.0-8.5 s), the replay's default
    d_leaf_m: float = 12.0  # calibrated, behaviour stage; kept on seeds 2450-2569
    leaf_angle_deg: float = 45.0  # ours
    leaves: int = 4  # ours
    subgoal_radius_m: float = 0.5  # ours
    reacquire_timeout_s: float = 120.0  # ours
    arrive_radius_m: float = 3.0  # ours
    nav_rate_hz: float = 10.0  # ours (logging)
    flow_rate_hz: float = 1.0  # ours (logging)
    siz: SizParams = field(default_factory=SizParams)  # paper Table II
    declarer: str = DEFAULT_METHOD  # the paper's SIZ_M
    declarer_params: dict[str, Any] = field(default_factory=dict)  # none: the declarer's own

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "siz":
                if not isinstance(value, SizParams):
                    raise SimError(f"siz must be a SizParams, got {value!r}")
            elif f.name in ("declarer", "declarer_params"):
                continue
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
        self.declarer_spec()

    def declarer_spec(self) -> tuple[Method, Any]:
        """The declarer the vehicle flies and its parameters: ``siz`` for ``siz_m``, else
        the method's defaults, with ``lam_s``, ``threshold`` and the OpArea bounds
        ``x_min_m`` .. ``y_max_m`` (when the method has them) set to the simulator's
        ``lam_s``, ``threshold_v`` and OpArea, then ``declarer_params`` over them.
        A method that cannot fly online or a bad parameter is a :class:`SimError`."""
        try:
            method = get_method(self.declarer)
            if not method.online:
                raise ReplayError(f"method {method.name} cannot fly online", option="method")
            base = self.siz if method.name == DEFAULT_METHOD else method.defaults()
            names = {f.name for f in fields(base)}
            own = {k: v for k, v in (("lam_s", self.lam_s), ("threshold", self.threshold_v),
                                     ("x_min_m", self.x_min_m), ("x_max_m", self.x_max_m),
                                     ("y_min_m", self.y_min_m), ("y_max_m", self.y_max_m))
                   if k in names}
            if not isinstance(self.declarer_params, dict):
                raise ReplayError(f"declarer_params must be a table, got "
                                  f"{self.declarer_params!r}")
            return method, method.make_params(self.declarer_params, replace(base, **own))
        except ReplayError as err:
            raise SimError(f"declarer {self.declarer!r}: {err}", option=err.option) from err

    def _check_ranges(self) -> None:
        positive = ("dt_s", "t_max_s", "k_m2ps", "noise_omega_radps", "release_rate_hz",
                    "filament_q", "r0_sq_m2", "gain_v_m3", "full_scale_v", "cutoff_radii",
                    "max_speed_mps", "speed_tau_s", "max_turn_rate_dps", "heading_gain_ps",
                    "find_step_m", "d_leaf_m", "subgoal_radius_m", "reacquire_timeout_s",
                    "arrive_radius_m", "nav_rate_hz", "flow_rate_hz", "lam_s",
                    "hard_turn_rate_dps", "nav_drift_tau_s")
        non_negative = ("spinup_s", "noise_zeta", "noise_g_mps05", "sigma_mps05", "gamma_m2ps",
                        "threshold_v", "chem_noise_v", "flow_dir_sigma_deg", "pos_sigma_m",
                        "sensor_tau_s", "nav_drift_sigma_m")
        for name in positive:
            if getattr(self, name) <= 0:
                raise SimError(f"{name} must be > 0, got {getattr(self, name)!r}")
        for name in non_negative:
            if getattr(self, name) < 0:
                raise SimError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if self.t_max_s < self.dt_s:
            raise SimError(f"t_max_s must be at least one step dt_s = {self.dt_s:g} s (a "
                           f"mission needs a sample), got {self.t_max_s!r}")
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
        self._check_size()

    def _check_size(self) -> None:
        """Refuse runs that cannot fit in memory or finish in minutes (the ``MAX_*`` limits)."""
        steps = (self.spinup_s + self.t_max_s) / self.dt_s
        if steps > MAX_STEPS:
            raise SimError(f"spinup_s + t_max_s = {self.spinup_s + self.t_max_s:g} s at "
                           f"dt_s = {self.dt_s:g} s is {steps:.3g} steps, more than the limit "
                           f"of {MAX_STEPS} steps per run: shorten t_max_s or use a larger dt_s")
        alive = self.release_rate_hz * self.filament_lifetime_s
        if alive > MAX_FILAMENTS:
            raise SimError(f"release_rate_hz = {self.release_rate_hz:g} keeps about {alive:.3g} "
                           f"filaments alive (each lives about {self.filament_lifetime_s:.3g} s), "
                           f"more than the limit of {MAX_FILAMENTS}: lower release_rate_hz")
        if steps * alive > MAX_FILAMENT_STEPS:
            raise SimError(f"{steps:.3g} steps x about {alive:.3g} filaments alive is "
                           f"{steps * alive:.3g} filament moves, more than the limit of "
                           f"{MAX_FILAMENT_STEPS:.3g} per run: lower release_rate_hz or "
                           "t_max_s, or use a larger dt_s")

    @property
    def filament_lifetime_s(self) -> float:
        """How long a filament stays in the area, estimated: the area's diagonal at the
        mean flow speed, at most the whole run (spin-up included) in still water."""
        run_s = self.spinup_s + self.t_max_s
        speed = math.hypot(self.mean_u_mps, self.mean_v_mps)
        diagonal = math.hypot(self.x_max_m - self.x_min_m, self.y_max_m - self.y_min_m)
        return min(run_s, diagonal / speed) if speed > 0 else run_s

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
        """Every parameter as a JSON object (``siz`` nested, without the ``lam_s`` and
        ``threshold`` it takes from the top level), as stored in ``mission.json``."""
        doc = asdict(self)
        for name in SIM_OWNED:
            del doc["siz"][name]
        return doc


SIM_OWNED = ("lam_s", "threshold")
"""The :class:`SizParams` fields a simulation sets from its own ``lam_s`` and
``threshold_v``: not keys of its ``[siz]`` table."""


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
    if not isinstance(values.get("declarer", ""), str):
        raise SimError(f"{where}: declarer must be a method name, got {values['declarer']!r}")
    for name in ("grid_n", "leaves"):
        if isinstance(values.get(name), float) and values[name].is_integer():
            values[name] = int(values[name])
    return SimParams(**values)


def _siz_from(doc: Any, where: str) -> SizParams:
    if not isinstance(doc, dict):
        raise SimError(f"{where}: siz must be a table, got {doc!r}")
    known = {f.name for f in fields(SizParams)} - set(SIM_OWNED)
    unknown = sorted(set(doc) - known)
    if unknown:
        raise SimError(f"{where}: unknown key(s) {unknown} in [siz]; known: {sorted(known)}")
    try:
        return SizParams(**doc)
    except ReplayError as err:
        raise SimError(f"{where} [siz]: {err}", option=err.option) from err


def load_params(path: Path | str) -> SimParams:
    """Read :class:`SimParams` from a TOML file; raises :class:`SimError` naming the bad key."""
    return params_from_dict(read_toml(path, "simulation parameters", SimError), str(path))

