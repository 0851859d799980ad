"""The SUMO command line of one episode, built in one place: :func:`sumo_command`."""

from __future__ import annotations

from forl_ma.envs.tsc.config import TrafficConfig
from forl_ma.envs.tsc.scenario_files import ScenarioFiles
from forl_ma.envs.tsc.trips import SUMO_ARGS as TRIP_RECORDER_ARGS

__all__ = ["base_sumo_args", "sumo_command"]


def base_sumo_args(
    net_file: str,
    route_file: str,
    seed: int,
    time_to_teleport: float,
    begin_seconds: int = 0,
    *,
    warnings: bool = False,
) -> list[str]:
    """The core SUMO options every simulation of the env starts with (also the benchmarks' bare
    replays): network, routes, ``--seed``, quiet logs (SUMO's warnings too unless ``warnings``),
    ``--time-to-teleport`` [s], ``--begin`` [s]."""
    quiet = [] if warnings else ["--no-warnings", "true"]
    return [
        "-n", net_file, "-r", route_file, "--seed", str(seed),
        "--no-step-log", "true", *quiet, "--duration-log.disable", "true",
        "--time-to-teleport", str(time_to_teleport), "--begin", str(begin_seconds),
    ]  # fmt: skip


def sumo_command(config: TrafficConfig, files: ScenarioFiles, seed: int) -> list[str]:
    """SUMO options (without the binary) for one episode of the env ``config`` describes.

    Args:
        config: the env's settings.
        files: where its network, routes, additional files and tripinfo output are.
        seed: SUMO ``--seed`` of this episode.

    Returns:
        The argument list for :class:`~forl_ma.envs.tsc.simulation.Simulation`: network,
        routes, seed, quiet logs (SUMO's warnings shown only with ``sumo_warnings``), teleport
        time, begin; the trip-record device options (those
        the user also set in ``sumo_args`` are left to the user's: SUMO rejects repeats) or,
        with the emissions device, the tripinfo file; ``-a`` files; GUI start options; then
        the user's ``sumo_args``.
    """
    user = list(config.sumo_args)
    args = base_sumo_args(
        config.net_file,
        files.route_file,
        seed,
        config.time_to_teleport,
        config.begin_seconds,
        warnings=config.sumo_warnings,
    )
    if config.emissions_device:  # per-vehicle CO2 is only in the tripinfo file
        args += [
            "--tripinfo-output",
            files.tripinfo,
            "--tripinfo-output.write-unfinished",
            "true",
            "--device.emissions.probability",
            "1",
        ]
    elif config.vehicle_records:
        opts = list(TRIP_RECORDER_ARGS)
        args += [x for k, v in zip(opts[::2], opts[1::2]) if k not in user for x in (k, v)]
    additional = files.additional_files
    if additional:
        args += ["-a", ",".join(additional)]
    if config.render_mode == "human":
        args += ["--start", "true", "--quit-on-end", "true"]
    return args + user
