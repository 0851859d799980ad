"""The GLOSA fleet: equipped SUMO vehicles applying the advisory each simulated second.

The advisory is ``config.advisory``: the paper's Algorithm 1 (``"paper"``) or the
queue-aware variant (``"queue_aware"``, the default; :mod:`forl_ma.glosa.queue_advisory`),
or a list of components (:data:`forl_ma.glosa.config.ADVISORY_COMPONENTS`). The fleet adds
the components that need SUMO: the queue ahead on the vehicle's link lane
(``lane.getLastStepVehicleIDs`` / ``getLastStepHaltingNumber``, once per lane and second),
no advice within ``insertion_clear_m`` of where a vehicle was first seen, hysteresis, and the
speed factor 1.1 (``vehicle.setSpeedFactor``, restored after the light) for ``"speed_up"``.

Every simulated second (:meth:`GlosaFleet.step`, called from the env's step listener):

1. vehicles that departed in that second are drawn equipped with probability
   ``config.penetration`` (a generator seeded with ``[config.seed, episode]``); only equipped
   vehicles are subscribed (speed, allowed speed), so unequipped ones cost nothing;
2. per light, the timeline of what was *delivered* to the fleet is built once per second
   (:class:`~forl_ma.channels.SignalView` for forecast messages, cached per ``now``;
   :class:`~forl_ma.glosa.publishers.SumoProgramPlan` for a light SUMO runs);
3. for each equipped vehicle whose next light (SUMO ``getNextTLS``: light, link index,
   distance to the stop line [m]) is an advised light within ``config.range_m``, the advisory
   (e.g. :func:`forl_ma.glosa.advisory`, Algorithm 1) gives a target speed v̂ from the vehicle's
   link timeline (``timeline.link(tlsIndex)``: (T,) int8, second 0 = [now, now + 1));
4. v̂ below the vehicle's v_max is commanded with ``vehicle.setSpeed(vid, max(v̂, v −
   decel_s2·1 s))`` — SUMO's speed mode is left at its default (31: safe speed, acceleration
   and deceleration limits, right of way and red lights are all still respected, so advice can
   only make a vehicle slower than its car-following model allows, never unsafe); v̂ = v_max,
   leaving the range, passing the light, nothing delivered or a stopped vehicle release control
   with ``setSpeed(vid, -1)``.

Wrong forecasts: each second the state the light showed during the last second is compared
with what the delivered timeline said for that second; a mismatch counts in
``stats["wrong_forecast_s"]`` and, with ``on_wrong="release"``, that message is ignored (its
vehicles released) until a newer one arrives.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from forl_ma.glosa.advisory import STOPPED_SPEED, advisory_unchecked, min_arrival_time
from forl_ma.glosa.config import GlosaConfig
from forl_ma.glosa.publishers import SumoProgramPlan
from forl_ma.glosa.queue_advisory import (
    ADVISORY_FLAGS,
    QUEUE_HEADWAY_S,
    QUEUE_STARTUP_S,
    catches_green_faster,
    passable_timeline,
    queue_aware_target,
)
from forl_ma.glosa.signal_view import SignalView
from forl_ma.glosa.spat import SignalProgram, SpatTimeline, state_green

__all__ = ["GlosaFleet", "RECEIVER_ID"]

#: Receiver id of the fleet on the channel.
RECEIVER_ID = "glosa_fleet"
#: with the ``"speed_up"`` component: the speed factor a vehicle gets to catch the green
#: showing now (SUMO's ``device.glosa.max-speedfactor`` default)
MAX_SPEED_FACTOR = 1.1
#: with ``"green_no_slow"``: a vehicle whose earliest arrival is at most this long [s] after
#: the end of the green showing now is not slowed (it may still pass on the yellow)
GREEN_TOLERANCE_S = 2.0


class GlosaFleet:
    """Equipped vehicles of one simulation reading one channel.

    Args:
        config: the :class:`~forl_ma.glosa.config.GlosaConfig`.
        signals: ``{tls_id: TrafficSignal}`` of the env (static description, ``green``).
        channel: the channel forecasts arrive on (the fleet subscribes as :data:`RECEIVER_ID`
            to the lights it advises for that have no ``plans`` entry).
        lights: ids of the lights whose approaching vehicles are advised.
        plans: ``{tls_id: SumoProgramPlan}`` for lights SUMO runs (read directly, no channel).
        receiver: channel receiver id.
    """

    def __init__(
        self, config: GlosaConfig, signals: Mapping[str, Any], channel, lights, plans=None, receiver: str = RECEIVER_ID
    ):
        self.config = config
        self.signals = dict(signals)
        self.lights = tuple(lights)
        self.plans: dict[str, SumoProgramPlan] = dict(plans or {})
        self.channel = channel
        self.receiver = receiver
        self.views: dict[str, SignalView] = {}
        for tls in self.lights:
            if tls in self.plans:
                continue
            ts = self.signals[tls]
            self.views[tls] = SignalView(
                SignalProgram(ts.green_phases, ts.yellow_time, ts.all_red_time, ts.delta_t, ts.link_lanes)
            )
        # an int previous green is exact only if a transition never spans a decision
        self._exact_prev = {tls: ts.yellow_time + ts.all_red_time <= ts.delta_t for tls, ts in self.signals.items()}
        if self.views:
            channel.subscribe(receiver, senders=list(self.views))
        self._components = config.components
        self._flags = {name: name in self._components for name in ADVISORY_FLAGS}
        self._paper = not any(self._flags.values())
        self._flags["queue"] = False  # the fleet applies the queue (cached per link and second)
        #: the flags of queue_advisory.queue_aware_target, in its order
        target_flags = ("earliest_arrival", "release_on_green", "full_speed_arrival", "known_green", "feasible_only")
        self._target_flags = tuple(self._flags[n] for n in target_flags)
        self._use_queue = "queue" in self._components
        self._advised_edges: frozenset[str] | None = None  # edges whose lanes lead into advised lights
        self._lane_length: dict[str, float] = {}  # lane → length [m] (the network is static)
        self._conn = None
        self.reset(0)

    # ------------------------------------------------------------ episode
    def reset(self, episode: int, now: float | None = None) -> None:
        """Forget vehicles and deliveries (called at env reset, before any vehicle departs).
        With ``now`` [s] (the reset time, signals bound), the greens shown then are noted as
        the state before a first decision at ``now``."""
        self._rng = np.random.default_rng([self.config.seed, int(episode)])
        #: vehicle id → equipped? for every vehicle that departed this episode.
        self.equipped: dict[str, bool] = {}
        self._active: dict[str, None] = {}  # equipped and still in the network (ordered: deterministic)
        self._controlled: dict[str, float] = {}  # vehicle id → last commanded speed [m/s]
        self._first_seen: dict[str, tuple[str, float]] = {}  # vehicle id → (light, distance [m]) first seen
        self._boosted: dict[str, tuple[str, float]] = {}  # vehicle id → (light, original speed factor)
        self._speed_factor: dict[str, float] = {}  # vehicle id → its own speed factor (read once)
        self._next: dict[str, list] = {}  # vehicle id → its next light on its lane (_next_light)
        self._links: dict[tuple[str, int], _Link] = {}  # (tls, tlsIndex) → its per-second timelines
        self._green_hist: dict[str, dict[float, int]] = {tls: {} for tls in self.views}
        self._wrong: dict[str, Any] = {}  # tls → message found wrong (on_wrong="release")
        self._prev_now: dict[str, tuple[float, np.ndarray]] = {}  # tls → (time, links[:, 0])
        for view in self.views.values():
            view.reset()
        for plan in self.plans.values():
            plan.reset()
        #: counters of the episode: ``advised_vehicle_s`` (vehicle-seconds with a speed below
        #: v_max commanded), ``released`` (control handed back), ``wrong_forecast_s``
        #: (light-seconds whose delivered state was wrong), ``min_message_age_s`` (smallest
        #: ``now - message.time`` of a message used; inf if none), ``equipped``/``departed``,
        #: ``messages`` (forecast messages taken) and ``delivered_steps`` (their summed horizon:
        #: ``delivered_steps / messages`` is the mean delivered L after horizon cap / confidence
        #: filter).
        self.stats: dict[str, float] = {
            "advised_vehicle_s": 0,
            "released": 0,
            "wrong_forecast_s": 0,
            "min_message_age_s": math.inf,
            "equipped": 0,
            "departed": 0,
            "messages": 0,
            "delivered_steps": 0,
            "sped_up": 0,
        }
        if now is not None:
            self._note_greens(float(now))

    def _note_greens(self, now: float) -> None:
        for tls, hist in self._green_hist.items():
            hist[now] = int(self.signals[tls].green)  # green before the decision at `now`
            if len(hist) > 16:
                del hist[min(hist)]

    @property
    def controlled(self) -> dict[str, float]:
        """Vehicles under speed advice now: id → commanded speed [m/s]."""
        return dict(self._controlled)

    # ------------------------------------------------------------ per second
    def _timelines(self, conn, now: float) -> dict[str, SpatTimeline | None]:
        out: dict[str, SpatTimeline | None] = {}
        for tls, plan in self.plans.items():
            out[tls] = plan.timeline(conn, now)
        for tls, view in self.views.items():
            hist = self._green_hist[tls]
            msg = self.channel.latest(self.receiver, tls, now)
            if msg is not None and msg is not view.message:
                prev = hist.get(msg.time) if self._exact_prev[tls] else None
                if view.update(msg, previous_action=prev):
                    self.stats["messages"] += 1
                    self.stats["delivered_steps"] += msg.horizon
            tl = view.timeline(now) if view.message is not None else None
            # was the delivered state of the last second right?
            shown = None
            last = self._prev_now.get(tls)
            if last is not None and last[0] == now - 1.0:
                shown = state_green(conn.trafficlight.getRedYellowGreenState(tls))
                if not np.array_equal(shown, last[1]):
                    self.stats["wrong_forecast_s"] += 1
                    if self.config.on_wrong == "release":
                        self._wrong[tls] = view.message
            if tl is not None and tl.horizon > 0:
                self._prev_now[tls] = (now, tl.links[:, 0].copy())
            else:
                self._prev_now.pop(tls, None)
            if tl is not None and self._wrong.get(tls) is view.message:
                tl = None
            if tl is not None and tl.horizon > 0:
                self.stats["min_message_age_s"] = min(self.stats["min_message_age_s"], now - view.message.time)
            out[tls] = tl
        return out

    def _release(self, vehicle, vid: str) -> None:
        if self._controlled.pop(vid, None) is not None:
            try:
                vehicle.setSpeed(vid, -1.0)
            except Exception:  # the vehicle left in this very second
                pass
            self.stats["released"] += 1

    def _next_light(self, vehicle, vid: str, lane: str) -> list:
        """The vehicle's next light seen from its lane, read from SUMO once per lane (SUMO's
        ``getNextTLS`` follows the vehicle's best lanes, which change only with its lane):
        ``[lane, tls, link index, lane length or None, distance [m], allowed speed or None,
        _Link or None]``; ``tls`` None when no light lies ahead. A lane length means the
        light's link leaves this very lane, so the distance to its stop line is exactly
        ``length − position``, the same float ``getNextTLS`` computes; None means the light
        is further on and its distance is read from SUMO each second. The allowed speed
        [m/s] and the link are filled in when first needed."""
        nxt = vehicle.getNextTLS(vid)
        if not nxt:
            return [lane, None, -1, None, 0.0, None, None]
        tls, idx, dist, _state = nxt[0]
        if not lane:  # not on a lane now (e.g. teleporting): read again next second
            return [lane, tls, int(idx), None, dist, None, None]
        length = self._lane_length.get(lane)
        if length is None:
            length = self._lane_length[lane] = self._conn.lane.getLength(lane)
        exact = dist == length - vehicle.getLanePosition(vid)
        return [lane, tls, int(idx), length if exact else None, dist, None, None]

    def _advised_ahead(self, vehicle, vid: str) -> bool:
        """Whether an edge leading into an advised light lies ahead on the vehicle's route
        (after the edge it is on or has just left). A vehicle without one is dropped from the
        fleet's loop: nothing could be advised to it any more (unless it is rerouted)."""
        edges = self._advised_edges
        if edges is None:
            edges = self._advised_edges = frozenset(
                lane.rsplit("_", 1)[0] for tls in self.lights for lane in (self.signals[tls].link_lanes or ()) if lane
            )
        route = vehicle.getRoute(vid)
        return any(e in edges for e in route[vehicle.getRouteIndex(vid) + 1 :])

    def _link(self, tls: str, idx: int, tl: SpatTimeline) -> _Link:
        lk = self._links.get((tls, idx))
        if lk is None:
            lanes = tl.link_lanes if tl.link_lanes is not None else self.signals[tls].link_lanes
            lane = lanes[idx] if lanes is not None and idx < len(lanes) else None
            lk = self._links[(tls, idx)] = _Link(idx, lane if self._use_queue else None)
        return lk

    def step(self, env) -> None:
        """Advise equipped vehicles at the env's current second (the env's step listener)."""
        conn, now = env.conn, float(env.sim_time)
        self._conn = conn
        vehicle, cfg = conn.vehicle, self.config
        next_cache = self._next
        for vid in conn.simulation.getArrivedIDList():
            self._active.pop(vid, None)
            self._controlled.pop(vid, None)
            self._first_seen.pop(vid, None)
            self._boosted.pop(vid, None)
            self._speed_factor.pop(vid, None)
            next_cache.pop(vid, None)
        p = cfg.penetration
        for vid in conn.simulation.getDepartedIDList():
            eq = bool(self._rng.random() < p)
            self.equipped[vid] = eq
            self.stats["departed"] += 1
            if eq:
                self.stats["equipped"] += 1
                self._active[vid] = None
        self._note_greens(now)
        if not self._active:
            return
        timelines = self._timelines(conn, now)
        # light → (timeline, links, second of its cyclic plan or None), lights with one only
        lights_now: dict[str, tuple] = {}
        for tls, tl in timelines.items():
            if tl is not None and tl.horizon > 0:
                plan = self.plans.get(tls)
                lights_now[tls] = (tl, tl.n_links, plan.cycle_second if plan is not None else None)
        rng_m = math.inf if cfg.range_m is None else cfg.range_m
        v_min, a_max, horizon, decel = cfg.v_min, cfg.a_max, cfg.horizon_s, cfg.decel_s2
        comp = self._components
        use_paper = self._paper
        flags = self._target_flags
        clear_m = cfg.insertion_clear_m if "approach_range" in comp else None
        hyst = cfg.hysteresis_mps if "hysteresis" in comp else 0.0
        speed_up = "speed_up" in comp
        paper_path = use_paper and not speed_up
        free_discharge = "free_discharge" in comp
        halting_ahead = "halting_ahead" in comp
        green_no_slow = "green_no_slow" in comp
        lanes_now: dict[str, list] = {}  # lane → [vehicle ids, halting, _halting_after], once per second
        first_seen = self._first_seen
        controlled, boosted = self._controlled, self._boosted
        get_lane, get_pos, get_speed = vehicle.getLaneID, vehicle.getLanePosition, vehicle.getSpeed
        fixed_vmax = float(cfg.v_max) if cfg.v_max is not None else None
        advised = 0
        done: list[str] = []  # vehicles that will meet no advised light any more
        for vid in self._active:
            lane_id = get_lane(vid)
            nc = next_cache.get(vid)
            v: float | None = None  # speed [m/s], read when needed
            fresh = nc is None or nc[0] != lane_id or not lane_id  # a new lane: read its next light
            if fresh:
                nc = self._next_light(vehicle, vid, lane_id)
                next_cache[vid] = nc
                dist = nc[4]
            elif nc[1] is None:
                dist = 0.0
            elif (
                (v := get_speed(vid)) < STOPPED_SPEED
                and vid not in controlled
                and vid not in boosted
                and (paper_path or _red_now(nc, lights_now, now))
            ):
                continue  # stopped, on a lane already seen, nothing to release: no advice
            elif nc[3] is not None:
                dist = nc[3] - get_pos(vid)
            else:  # the light lies beyond this lane: SUMO's distance, exactly
                nxt = vehicle.getNextTLS(vid)
                if not nxt:
                    nc = next_cache[vid] = [lane_id, None, -1, None, 0.0, None, None]
                    fresh = True
                else:
                    dist = nxt[0][2]
            tls = nc[1]
            if tls is None:
                if vid in controlled:
                    self._release(vehicle, vid)
                if vid in boosted:
                    self._unboost(vehicle, vid)
                # the route ahead changes only with the edge (no rerouting): asked once per lane
                if fresh and lane_id and not self._advised_ahead(vehicle, vid):
                    done.append(vid)  # past the last advised light of its route
                continue
            if clear_m is not None:
                seen = first_seen.get(vid)
                if seen is None or seen[0] != tls:
                    first_seen[vid] = seen = (tls, dist)
                if dist > seen[1] - clear_m:
                    if vid in controlled:
                        self._release(vehicle, vid)
                    continue
            if boosted:
                boost = boosted.get(vid)
                if boost is not None and boost[0] != tls:  # passed the light it was sped up for
                    self._unboost(vehicle, vid)
            light = lights_now.get(tls)
            idx = nc[2]
            if light is None or dist > rng_m or idx >= light[1]:
                if vid in controlled:
                    self._release(vehicle, vid)
                continue
            if fixed_vmax is not None:
                vmax = fixed_vmax
            else:
                vmax = nc[5]
                if vmax is None:  # constant on a lane; a changed speed factor drops it
                    vmax = nc[5] = vehicle.getAllowedSpeed(vid)
            if vmax <= 0.0:
                if vid in controlled:
                    self._release(vehicle, vid)
                continue
            lk = nc[6]
            if lk is None:
                lk = nc[6] = self._link(tls, idx, light[0])
            if lk.now != now:
                lk.refresh(light, now)
            link_tl = lk.timeline
            if v is None:
                v = get_speed(vid)
            if v < STOPPED_SPEED and (paper_path or link_tl[0] == 0):
                # stopped: no advice (both advisories), and no speed-up while red shows
                if vid in boosted:
                    self._unboost(vehicle, vid)
                if vid in controlled:
                    self._release(vehicle, vid)
                continue
            if v < 0.0:
                v = 0.0
            if dist < 0.0:
                dist = 0.0
            vlow = v_min if v_min < vmax else vmax
            if paper_path:
                target = advisory_unchecked(v, dist, link_tl, v_min=vlow, v_max=vmax, a_max=a_max, horizon=horizon)
            else:
                ahead = halting = 0
                lane = lk.lane
                if lane is not None:
                    info = lanes_now.get(lane)
                    if info is None:
                        info = lanes_now[lane] = [
                            conn.lane.getLastStepVehicleIDs(lane),
                            conn.lane.getLastStepHaltingNumber(lane),
                            None,
                        ]
                    ids, halting = info[0], info[1]
                    if lane_id == lane:
                        # SUMO lists a lane's vehicles from its start to its end
                        try:
                            pos = ids.index(vid)
                        except ValueError:
                            pos = len(ids) - 1
                        ahead = len(ids) - 1 - pos
                        if halting_ahead and halting:
                            after = info[2]
                            if after is None:
                                after = info[2] = _halting_after(vehicle, ids)
                            halting = after[pos]
                    else:
                        ahead = len(ids)
                    if halting > ahead:
                        halting = ahead
                    if free_discharge and halting and link_tl[0] == 1 and lane_id == lane:
                        if vid in controlled:  # in a discharging queue: car-following decides
                            self._release(vehicle, vid)
                        continue
                passable = link_tl
                if ahead or halting:
                    pkey = (ahead << 20) | halting
                    passable = lk.passables.get(pkey)
                    if passable is None:
                        passable = lk.passables[pkey] = passable_timeline(
                            link_tl, ahead, halting, QUEUE_HEADWAY_S, QUEUE_STARTUP_S
                        )
                if speed_up:
                    if vid in boosted:
                        if passable[0] == 1:
                            if vid in controlled:
                                self._release(vehicle, vid)
                            continue  # keep the raised speed factor through this green
                        self._unboost(vehicle, vid)
                    elif passable[0] == 1:
                        sf = self._speed_factor.get(vid)
                        if sf is None:
                            sf = self._speed_factor[vid] = vehicle.getSpeedFactor(vid)
                        if sf < MAX_SPEED_FACTOR and catches_green_faster(
                            v, dist, passable, v_max=vmax, v_fast=vmax * MAX_SPEED_FACTOR / sf, a_max=a_max
                        ):
                            if vid in controlled:
                                self._release(vehicle, vid)
                            vehicle.setSpeedFactor(vid, MAX_SPEED_FACTOR)
                            nc[5] = None  # the allowed speed changes with the speed factor
                            boosted[vid] = (tls, sf)
                            self.stats["sped_up"] += 1
                            continue
                # ``passable`` already holds the queue
                target = queue_aware_target(v, dist, passable, vlow, vmax, a_max, horizon, *flags)
                if green_no_slow and target < vmax and link_tl[0] == 1:
                    try:
                        end = link_tl.index(0)
                    except ValueError:
                        end = len(link_tl)
                    if min_arrival_time(v, dist, vmax, a_max) < end + GREEN_TOLERANCE_S:
                        target = vmax  # it nearly makes the green showing now: let it try
            old = controlled.get(vid)
            if target >= vmax - 1e-6 or (old is None and target >= vmax - hyst):
                if old is not None:
                    self._release(vehicle, vid)
                continue
            cmd = target if target > v - decel else v - decel
            advised += 1
            if old is not None and abs(cmd - old) < hyst:
                continue  # SUMO keeps the last setSpeed
            vehicle.setSpeed(vid, cmd)
            controlled[vid] = cmd
        self.stats["advised_vehicle_s"] += advised
        for vid in done:
            del self._active[vid]
            next_cache.pop(vid, None)

    def _unboost(self, vehicle, vid: str) -> None:
        _tls, sf = self._boosted.pop(vid)
        nc = self._next.get(vid)
        if nc is not None:
            nc[5] = None  # the allowed speed changes with the speed factor
        try:
            vehicle.setSpeedFactor(vid, sf)
        except Exception:  # the vehicle left in this very second
            pass


def _red_now(nc: list, lights_now: dict, now: float) -> bool:
    """Whether nothing can be advised now to a stopped vehicle with next-light entry ``nc``
    (see ``GlosaFleet._next_light``): its light has no usable timeline now, or its link
    shows red in the second starting now (no speed-up then). False when its link is not
    known yet (the fleet then takes the full path)."""
    light = lights_now.get(nc[1])
    if light is None or nc[2] >= light[1]:
        return True
    lk = nc[6]
    if lk is None:
        return False
    if lk.now != now:
        lk.refresh(light, now)
    return lk.timeline[0] == 0


def _halting_after(vehicle, ids) -> list[int]:
    """``out[i]``: how many of ``ids[i + 1:]`` (the vehicles ahead of ``ids[i]`` on a lane,
    SUMO's order from the lane's start to its end) halt now (speed < 0.1 m/s, SUMO's
    halting threshold)."""
    out = [0] * len(ids)
    n = 0
    for i in range(len(ids) - 1, -1, -1):
        out[i] = n
        if vehicle.getSpeed(ids[i]) < STOPPED_SPEED:
            n += 1
    return out


class _Link:
    """One signal link (light, tlsIndex) seen by the fleet: its timeline for the current
    second as a list, and the passable timelines computed from it per queue (ahead, halting).
    For a light running a cyclic plan, both are kept per second of the cycle (the same second
    of every cycle has the same timeline)."""

    __slots__ = ("idx", "lane", "now", "timeline", "passables", "by_cycle")

    def __init__(self, idx: int, lane: str | None):
        self.idx, self.lane = idx, lane  # lane: the link's incoming lane (for the queue) or None
        self.now = math.nan
        self.timeline: list = []
        self.passables: dict[int, list] = {}
        self.by_cycle: dict[int, tuple[list, dict[int, list]]] = {}

    def refresh(self, light: tuple, now: float) -> None:
        """Take the light's timeline of second ``now``: ``light`` = (SpatTimeline, links,
        second of the cycle or None)."""
        tl, _n, cyc = light
        if cyc is None:
            self.timeline, self.passables = tl.links[self.idx].tolist(), {}
        else:
            entry = self.by_cycle.get(cyc)
            if entry is None:
                entry = self.by_cycle[cyc] = (tl.links[self.idx].tolist(), {})
            self.timeline, self.passables = entry
        self.now = now
