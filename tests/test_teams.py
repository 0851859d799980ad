"""Mixed teams and groups as one command: RunConfig.partners / groups, from the CLI to a run
folder that a fresh process rebuilds (evaluate, finetune, probe, load_run)."""

import json
import subprocess
import sys

import pytest

from forl_ma.cli import main as cli_main
from forl_ma.envs.spec import EnvSpec
from forl_ma.runs.config import AlgoSpec, ConfigError, RunConfig
from forl_ma.runs.evaluation import evaluate_policy
from forl_ma.runs.teams import Team, plan_team
from forl_ma.runs.training import load_run, train

TINY = ["--n-envs", "1", "--algo-kwargs", '{"n_steps": 32, "batch_size": 32, "n_epochs": 1}', "--net-arch", "16"]
TOY = "forl_ma.testing.toy_envs:ToyEnv"  # agent "d": Discrete(3), agent "c": Box(2)
FIRST_ACTION = "forl_ma.testing.scripted_policies:first_action"
ZERO = "forl_ma.testing.scripted_policies:ZeroActionPartner"


def _config(env=TOY, method="ppo", **fields):
    algo = AlgoSpec(n_envs=2, kwargs=dict(n_steps=16, batch_size=16, n_epochs=1), net_arch=(8,))
    return RunConfig.for_method(method, EnvSpec(env), algo=algo, timesteps=64, **fields)


def test_default_plan_is_one_shared_policy_and_configs_without_a_team_are_written_as_before():
    plan = plan_team(_config("forl_ma.testing.toy_envs:ClockEnv"))
    assert plan.groups == {"agents": ["agent_0"]} and plan.partners == {} and plan.is_default
    assert "partners" not in RunConfig().to_dict() and "groups" not in RunConfig().to_dict()


def test_agents_of_different_spaces_are_grouped_automatically_instead_of_an_error():
    plan = plan_team(_config())
    assert plan.groups == {"d": ["d"], "c": ["c"]} and plan.grouped


@pytest.mark.parametrize(
    "fields, message",
    [
        (dict(partners={"nobody": "random"}), "'nobody' is neither an agent"),
        (dict(groups={"all": ("d", "c")}), "mixes agents of different observation/action spaces"),
        (dict(groups={"d": ("d",)}), r"agents \['c'\] are neither in a trained group nor given a partner"),
        (dict(groups={"d": ("d", "ghost")}, partners={"c": "random"}), "'ghost' is not an agent"),
        (dict(partners={"d": "random", "c": "random"}), "nothing is left to train"),
        (dict(partners={"c": "no_such_module_xyz:policy"}), "cannot import"),
        (dict(partners={"c": "forl_ma.testing.scripted_policies:nothing_here"}), "has no 'nothing_here'"),
    ],
)
def test_team_errors_name_the_problem(fields, message):
    with pytest.raises(ConfigError, match=message):
        plan_team(_config(**fields))


def test_config_level_team_errors():
    with pytest.raises(ConfigError, match="both in a trained group and given a partner"):
        _config(groups={"d": ("d",)}, partners={"d": "random"})
    with pytest.raises(ConfigError, match="'auto', a mapping"):
        _config(groups="bysize")
    with pytest.raises(ConfigError, match="in two groups"):
        _config(groups={"x": ("d",), "y": ("d",)})
    with pytest.raises(ConfigError, match="chosen FoRL agents"):
        plan_team(
            RunConfig.for_method(
                "rc", EnvSpec(TOY, agents=("d",)), forecast={"horizon": 2}, partners={"d": "random"}, timesteps=8
            )
        )


def test_config_json_round_trips_partners_and_groups():
    cfg = _config(groups={"d": ("d",)}, partners={"c": ZERO})
    assert RunConfig.from_dict(json.loads(json.dumps(cfg.to_dict()))) == cfg
    assert RunConfig.from_dict({**RunConfig().to_dict(), "groups": "auto"}).groups == "auto"


def test_cli_partner_and_groups_flags_and_their_errors(tmp_path, capsys):
    out = tmp_path / "bad"
    assert cli_main(["train", "--env", TOY, "--partner", "c=random", "--partner", "c=random", "--out", str(out)]) == 2
    assert "given twice" in capsys.readouterr().err and not out.exists()
    assert cli_main(["train", "--env", TOY, "--groups", '{"all": ["d", "c"]}', "--out", str(out)]) == 2
    assert "mixes agents of different" in capsys.readouterr().err and not out.exists()


@pytest.mark.slow
def test_grouped_run_trains_each_group_and_a_fresh_process_rebuilds_the_team(tmp_path):
    run = tmp_path / "toy"
    cmd = ["train", "--env", TOY, "--method", "rc+lc", "-L", "2", "--timesteps", "128", *TINY, "--out", str(run)]
    assert cli_main(cmd) == 0
    grouping = json.loads((run / "grouping.json").read_text())
    assert grouping["groups"] == {"d": ["d"], "c": ["c"]} and grouping["partners"] == {}
    for g in ("d", "c"):
        assert (run / "groups" / g / "checkpoints" / "latest.json").is_file()
        assert (run / "groups" / g / "model.zip").is_file()
    assert json.loads((run / "run.json").read_text())["status"] == "completed"
    code = (
        "import sys, json\n"
        "from forl_ma.runs.training import load_run\n"
        "from forl_ma.runs.evaluation import evaluate_policy\n"
        f"config, team = load_run({str(run)!r})\n"
        "r = evaluate_policy(team, config.env, episodes=1)\n"
        "spaces = {g: str(m.action_space) for g, m in team.models.items()}\n"
        "print(json.dumps({'groups': sorted(team.models), 'spaces': spaces, 'agents': sorted(r['r_env_per_agent'])}))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    assert got["groups"] == ["c", "d"] and got["agents"] == ["c", "d"]
    assert got["spaces"]["d"].startswith("MultiDiscrete") and got["spaces"]["c"].startswith("Box")
    # finetune the grouped run: both groups continue from their trained weights
    ft = tmp_path / "toy_ft"
    assert cli_main(["finetune", str(run), "--kappa", "0.2", "--timesteps", "64", "--out", str(ft)]) == 0
    config, team = load_run(ft)
    assert isinstance(team, Team) and config.forecast.kappa == 0.2 and config.init_from == str(run)
    assert all(m.num_timesteps > 64 for m in team.models.values())


@pytest.mark.slow
def test_mixed_team_on_pursuit_from_one_cli_command_then_evaluate_finetune_probe(tmp_path):
    pytest.importorskip("pettingzoo.sisl.pursuit_v6")
    run = tmp_path / "mixed"
    env_kwargs = '{"n_pursuers": 2, "n_evaders": 2, "x_size": 8, "y_size": 8, "max_cycles": 30, "obs_range": 5}'
    cmd = [
        "train",
        "--env",
        "pettingzoo.sisl.pursuit_v6",
        "--env-kwargs",
        env_kwargs,
        "--method",
        "rc+lc",
        "-L",
        "2",
        "--forl-agents",
        "pursuer_0",
        "--partner",
        f"pursuer_1={FIRST_ACTION}",
        "--timesteps",
        "128",
        *TINY,
        "--out",
        str(run),
    ]
    assert cli_main(cmd) == 0
    grouping = json.loads((run / "grouping.json").read_text())
    assert grouping["groups"] == {"agents": ["pursuer_0"]} and grouping["partners"] == {"pursuer_1": FIRST_ACTION}
    proc = subprocess.run(
        [sys.executable, "-m", "forl_ma.cli", "evaluate", str(run), "--episodes", "1"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    result = json.loads((run / "eval.json").read_text())
    assert set(result["r_env_per_agent"]) == {"pursuer_0", "pursuer_1"} and set(result["IF"]) == {"2"}
    ft = tmp_path / "mixed_ft"
    assert cli_main(["finetune", str(run), "--lam", "0.1", "--timesteps", "64", "--out", str(ft)]) == 0
    assert json.loads((ft / "grouping.json").read_text())["partners"] == {"pursuer_1": FIRST_ACTION}
    probe_out = tmp_path / "probe"
    argv = [str(ft), "--horizons", "2", "--train", "60", "--val", "20", "--test", "20", "--epochs", "1"]
    assert (
        cli_main(["probe", *argv, "--no-wmu", "--no-q", "--no-sap-is", "--out", str(probe_out), "--no-progress"]) == 0
    )
    report = json.loads(next(probe_out.rglob("*.json")).read_text())
    assert {"pursuer_0", "pursuer_1"} <= set(json.dumps(report).replace('"', " ").split())


def test_team_in_python_with_a_run_folder_partner(tmp_path):
    first = train(_config(groups={"d": ("d",)}, partners={"c": ZERO}), tmp_path / "first", print_every_s=None)
    # the trained "d" now acts as a partner from its run folder while "c" trains
    second = train(_config(partners={"d": str(first)}), tmp_path / "second", print_every_s=None)
    config, team = load_run(second)
    assert team.plan.groups == {"agents": ["c"]} and team.plan.partners == {"d": str(first)}
    result = evaluate_policy(team, config.env, episodes=1)
    assert set(result["r_env_per_agent"]) == {"d", "c"}
