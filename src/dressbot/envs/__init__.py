"""Gymnasium environments of the dressing tasks (``pip install dressbot[envs]``).

Registered ids (``import dressbot.envs`` registers them; ``gymnasium.make(id, **kwargs)``):

* ``dressbot/GloveDressing-v0`` — seed 000, :mod:`dressbot.envs.glove`;
* ``dressbot/TShirtDressing-v0`` — seed 001, :mod:`dressbot.envs.tshirt`;
* ``dressbot/ShoeFitting-v0`` — seed 002, :mod:`dressbot.envs.shoe`;
* ``dressbot/JacketDressing-v0`` — seed 003, :mod:`dressbot.envs.jacket`.

Every env is a :class:`~dressbot.envs.base.DressingEnv` over one task's world and robot; a task's own
controller runs as a policy with :class:`~dressbot.envs.lockstep.ControllerPolicy`.
"""

from __future__ import annotations

import gymnasium as gym

from dressbot.envs.base import DressingEnv, EnvTask, TaskSpec, make_env_factory
from dressbot.envs.lockstep import ControllerPolicy

ENV_IDS = ("dressbot/GloveDressing-v0", "dressbot/TShirtDressing-v0", "dressbot/ShoeFitting-v0",
           "dressbot/JacketDressing-v0")


def make_glove_env(**kwargs: object) -> DressingEnv:
    from dressbot.envs.glove import make_glove_spec

    return make_env_factory(make_glove_spec)(**kwargs)


def make_tshirt_env(**kwargs: object) -> DressingEnv:
    from dressbot.envs.tshirt import make_tshirt_spec

    return make_env_factory(make_tshirt_spec)(**kwargs)


def make_shoe_env(**kwargs: object) -> DressingEnv:
    from dressbot.envs.shoe import make_shoe_spec

    return make_env_factory(make_shoe_spec)(**kwargs)


def make_jacket_env(**kwargs: object) -> DressingEnv:
    from dressbot.envs.jacket import make_jacket_spec

    return make_env_factory(make_jacket_spec)(**kwargs)


_ENTRY_POINTS = {"dressbot/GloveDressing-v0": "dressbot.envs:make_glove_env",
                 "dressbot/TShirtDressing-v0": "dressbot.envs:make_tshirt_env",
                 "dressbot/ShoeFitting-v0": "dressbot.envs:make_shoe_env",
                 "dressbot/JacketDressing-v0": "dressbot.envs:make_jacket_env"}


def _register() -> None:
    for env_id in ENV_IDS:
        if env_id not in gym.registry:
            gym.register(env_id, entry_point=_ENTRY_POINTS[env_id])


_register()

__all__ = ["ENV_IDS", "ControllerPolicy", "DressingEnv", "EnvTask", "TaskSpec", "make_env_factory", "make_glove_env",
           "make_jacket_env", "make_shoe_env", "make_tshirt_env"]
