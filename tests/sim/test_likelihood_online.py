"""The vehicle flying the ``likelihood`` declarer online declares as the offline replay."""

from click.testing import CliRunner

from cptlogs.sim.mission import write_mission
from cptlogs.sim.params import SimParams
from cptlogs.sim.run import run
from tests.conftest import assert_declares_as_online


def test_the_offline_replay_of_a_likelihood_mission_gives_the_online_declaration(tmp_path):
    params = SimParams(t_max_s=400.0, declarer="likelihood")
    result = run(params, seed=7000)
    assert result.declared and result.end == "returned"
    write_mission(result, tmp_path / "m")
    online = {"declared": result.declared, "t_s": result.decl_t_s, "x_m": result.decl_x_m,
              "y_m": result.decl_y_m, "n_lcdps_seen": result.decl_n_lcdps,
              "n_hits": result.n_hits}
    assert_declares_as_online(CliRunner(), tmp_path / "m", online)
    # the grid the vehicle used is the OpArea, recorded with the mission
    method, declarer = params.declarer_spec()
    assert method.name == "likelihood"
    assert (declarer.x_min_m, declarer.x_max_m, declarer.y_min_m, declarer.y_max_m) == (
        0.0, 100.0, -50.0, 50.0)
