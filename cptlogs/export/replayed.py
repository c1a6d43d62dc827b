"""The declaration an export carries: the one given, checked to be a replay of the mission
(:func:`check_replay_of`), or the default SIZ_M replay (as ``cptlogs declare`` with no
options).  Every export format (NetCDF, GeoJSON, KML, tables, Foxglove MCAP) takes it
from :func:`declaration_for`."""

from typing import TYPE_CHECKING, TypeGuard

import numpy as np

from cptlogs.dataset.mission import Mission
from cptlogs.errors import ExportError
from cptlogs.humanfmt import count

if TYPE_CHECKING:
    from cptlogs.replay.declare import Declaration


def has_lcdps(declaration: "Declaration | None") -> "TypeGuard[Declaration]":
    """Whether ``declaration`` evaluates at LCDPs (``siz_m``, ``upflow_cluster``), so that
    its table holds LCDPs (and, for ``siz_m``, a SIZ box) to export; a method evaluated at
    every sample (``likelihood``) exports its declared source alone."""
    return declaration is not None and declaration.method.per_lcdp


def has_siz_boxes(declaration: "Declaration | None") -> "TypeGuard[Declaration]":
    """Whether ``declaration``'s evaluations are SIZ_M's, with a box diagonal ``r_m`` and
    a SIZ box each (``siz_m``); another LCDP method (``upflow_cluster``) exports its LCDPs
    and declared source without them."""
    return has_lcdps(declaration) and "r_m" in declaration.lcdps


def declaration_for(mission: Mission, declaration: "Declaration | None") -> "Declaration | None":
    """``declaration``, checked by :func:`check_replay_of`, or without one the default
    replay of ``mission`` (``None`` when the mission lacks chem, nav or flow)."""
    if declaration is None:
        # imported here: ``cptlogs.export`` (the raw-log writers) loads no replay or figures
        from cptlogs.replay.declare import declare_if_possible

        return declare_if_possible(mission)
    check_replay_of(mission, declaration)
    return declaration


def check_replay_of(mission: Mission, declaration: "Declaration") -> None:
    """Raise :class:`ExportError` unless ``declaration`` is a replay of ``mission``.

    It must be a :class:`~cptlogs.replay.declare.Declaration` whose mission id is the
    mission's and, for an LCDP method, whose LCDPs (their exact ``t_last_ns``) are those
    of the mission's chem stream at the declaration's ``lam`` and threshold: a
    declaration of another mission, or of an earlier version of this one (chem edited,
    another ``t0``), would put its LCDPs and box at the wrong times.
    """
    from cptlogs.replay.declare import Declaration  # here: numba, as above
    from cptlogs.replay.lcdp import lam_ns, lcdp_times

    if not isinstance(declaration, Declaration):
        raise ExportError(f"declaration must be a Declaration (cptlogs.replay.declare.declare) "
                          f"or None, got {type(declaration).__name__} {declaration!r:.60}")
    mission_id = mission.meta.mission_id
    if declaration.mission_id != mission_id:
        raise ExportError(f"the declaration given is of mission {declaration.mission_id!r}, "
                          f"not of {mission_id!r}: replay this mission instead")
    if not has_lcdps(declaration):
        return
    own = np.empty(0, np.int64) if "chem" not in mission.streams else lcdp_times(
        mission, declaration.threshold, lam_ns(declaration.params.lam_s))[1]
    given = declaration.lcdps["t_last_ns"].to_numpy(np.int64)
    if not np.array_equal(own, given):
        raise ExportError(
            f"the declaration's {count(len(given), 'LCDP')} are not those of mission "
            f"{mission_id!r} ({count(len(own), 'LCDP')} at lam {declaration.lam_s:g} s and "
            f"threshold {declaration.threshold:g}): replay this mission to export it")
