"""Action masks from the env's infos to the learners, sb3-contrib style (NumPy only, no torch).

An env that can forbid actions says so with an attribute ``action_masking = True`` (the traffic
envs set it when ``min_green > 0`` or a yellow + all-red transition outlasts the decision step)
and puts ``infos[agent]["action_mask"]`` (0/1 per action of the agent's executed action,
shape (n,)) into every reset and step info. The FoRL wrapper turns it into one mask per slot of
the augmented action, ``(mask, ones, …, ones)``: slot 0 (the executed action A_t) is masked,
the forecast slots Â_{t+1}, …, Â_{t+L-1} are not (see :func:`forl_ma.forl.FoRLWrapper`).

Masks reach the learner the way sb3-contrib's ``MaskablePPO`` expects: the vec envs
(:class:`~forl_ma.agents.vec_env.ParallelVecEnv`, each group's
:class:`~forl_ma.agents.groups.GroupVecEnv`) keep the masks of the last step's infos and answer
``env_method("action_masks")`` (one flat row per slot) and ``has_attr("action_masks")``
without a call into the env copies. A row is the concatenation of the per-slot masks, length
``n`` for ``Discrete(n)`` and ``sum(nvec)`` for ``MultiDiscrete(nvec)``; a slot whose info has
no mask (a dead slot, an agent that never forbids anything) gets all ones. Only Discrete and
MultiDiscrete actions are masked; ``Box`` actions never are (a mask over a continuous action
has no meaning), and an env without ``action_masking`` costs nothing: no mask is read or built.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

__all__ = ["MASKS_METHOD", "SlotMasks", "declares_action_masks", "flat_mask", "info_masks", "mask_size", "slot_masks"]

#: the method name sb3-contrib's ``get_action_masks`` / ``is_masking_supported`` look for
MASKS_METHOD = "action_masks"


def declares_action_masks(env: Any) -> bool:
    """Whether ``env`` (a PettingZoo env, through any wrapper that forwards attributes) puts
    ``action_mask`` into its infos: its ``action_masking`` attribute, default False."""
    try:
        return bool(getattr(env, "action_masking", False))
    except AttributeError:
        return False


def mask_size(space: spaces.Space) -> int | None:
    """Length of one flat mask row for ``space``: n for Discrete(n), sum(nvec) for
    MultiDiscrete(nvec); None for spaces that are never masked (Box and the rest)."""
    if isinstance(space, spaces.Discrete):
        return int(space.n)
    if isinstance(space, spaces.MultiDiscrete) and space.nvec.ndim == 1:
        return int(np.sum(space.nvec))
    return None


def flat_mask(mask: Any, size: int, agent: str = "?") -> np.ndarray:
    """One info mask as a flat bool row of length ``size``.

    Args:
        mask: an (n,) 0/1 array, or a tuple/list of per-slot arrays (the FoRL wrapper's form).
        size: :func:`mask_size` of the agent's action space.
        agent: named in the error.
    Raises:
        ValueError: the mask does not have ``size`` entries.
    """
    if isinstance(mask, (tuple, list)):
        row = np.concatenate([np.asarray(m).reshape(-1) for m in mask]) if mask else np.zeros(0)
    else:
        row = np.asarray(mask).reshape(-1)
    if row.shape[0] != size:
        raise ValueError(
            f"agent {agent!r}: action_mask has {row.shape[0]} entries, its action space needs {size} "
            "(n for Discrete(n), sum(nvec) for MultiDiscrete; the FoRL wrapper gives one array per slot)"
        )
    return row.astype(bool, copy=False)


def _current_info(info: Mapping) -> Mapping:
    """The info that describes the slot's *next* observation: after an auto-reset the reset's."""
    reset = info.get("reset_info")
    return reset if isinstance(reset, Mapping) else info


def slot_masks(infos: Sequence[Mapping], size: int) -> np.ndarray:
    """Flat masks of every slot from the vec env's infos (of the last reset or step), shape
    (len(infos), size) bool; ones where an info has no ``action_mask``."""
    out = np.ones((len(infos), size), dtype=bool)
    for i, info in enumerate(infos):
        mask = _current_info(info).get("action_mask")
        if mask is not None:
            out[i] = flat_mask(mask, size, str(info.get("agent", i)))
    return out


def info_masks(infos: Sequence[Mapping] | None, space: spaces.Space) -> np.ndarray | None:
    """Flat masks (B, size) of a batch of agents' infos (evaluation and probe rollouts), or
    None when no info carries a mask or ``space`` is never masked."""
    size = mask_size(space)
    if size is None or not infos or not any(isinstance(i, Mapping) and "action_mask" in i for i in infos):
        return None
    return slot_masks([i if isinstance(i, Mapping) else {} for i in infos], size)


class SlotMasks:
    """The masks of a vec env's slots for their current observations, kept from the infos of the
    last reset / step (what ``env_method("action_masks")`` answers).

    Args:
        space: the slots' action space (Box and other unmaskable spaces: never enabled).
        enabled: the env copies declare ``action_masking`` (else :meth:`update` does nothing).
        num_slots: the vec env's ``num_envs``.
    """

    def __init__(self, space: spaces.Space, enabled: bool, num_slots: int):
        self.size = mask_size(space)
        #: masks flow (a maskable space and an env that reports masks)
        self.enabled = bool(enabled) and self.size is not None
        self._rows = np.ones((num_slots, self.size or 0), dtype=bool) if self.enabled else None

    def update(self, infos: Sequence[Mapping]) -> None:
        """Take the masks of a reset's or step's per-slot infos (after an auto-reset: the reset's)."""
        if self.enabled:
            self._rows = slot_masks(infos, int(self.size))

    def current(self) -> np.ndarray:
        """(num_slots, size) bool.

        Raises:
            AttributeError: masks are not enabled (sb3-contrib's ``is_masking_supported`` then
                says False).
        """
        if self._rows is None:
            raise AttributeError(
                f"this vec env has no {MASKS_METHOD}: its env does not report action masks (no action_masking "
                "attribute) or its action space is not Discrete/MultiDiscrete"
            )
        return self._rows

    def rows(self, indices: Sequence[int]) -> list[np.ndarray]:
        """One row per slot index (``env_method("action_masks", indices=...)``)."""
        masks = self.current()
        return [masks[i] for i in indices]
