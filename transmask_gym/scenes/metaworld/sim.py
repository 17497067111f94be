"""Meta-World's own environment class, extended by the scene's model edit and placement hooks.

- :func:`make_metaworld_env`: an instance of the task's Meta-World class with the scene's edits.
- :func:`scene_env_class`: the (cached) subclass of the task's Meta-World class.
- :func:`metaworld_textures_dir`: Meta-World's ``assets/textures`` folder.

The subclass changes three things and keeps Meta-World's reset, reward and success code:

- ``_initialize_simulation`` builds the model through ``mujoco.MjSpec`` with
  :func:`~transmask_gym.scenes.metaworld.model.edit_spec` (distractors, textures, cameras) and
  :func:`~transmask_gym.scenes.metaworld.model.calibrate_wrist_camera`;
- ``reset_model`` runs Meta-World's reset (hand, target, goal from the frozen reset vector set by
  the scene, or, for range tasks, from Meta-World's own draw), then moves the distractors to the
  positions the scene sampled (or, where the scene set ``scene_distractor_placer``, to the
  positions that callback returns for the reset's observation: range tasks place distractors
  around the objects where Meta-World just put them);
- ``max_path_length`` is unbounded, so that gymnasium's ``TimeLimit`` truncates the episode and
  Meta-World never raises its "You must reset the env" error first.
"""

from __future__ import annotations

import functools
import pickle
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.spaces import Box

from transmask_gym._optional import import_optional
from transmask_gym.scenes.metaworld.model import (
    SceneEdit,
    calibrate_wrist_camera,
    distractor_name,
    edit_spec,
)
from transmask_gym.scenes.model_cache import cached_model

__all__ = ["make_metaworld_env", "metaworld_textures_dir", "scene_env_class"]

_UNBOUNDED_PATH_LENGTH = 2**62


def _import_metaworld() -> Any:
    import_optional("metaworld.env_dict", extra="metaworld", purpose="The Meta-World scenes")
    return import_optional("metaworld", extra="metaworld", purpose="The Meta-World scenes")


def metaworld_textures_dir() -> Path:
    """Meta-World's ``assets/textures`` folder."""
    metaworld = _import_metaworld()
    return Path(metaworld.__file__).parent / "assets" / "textures"


# The MjModel fields that Meta-World's ``reset_model`` edits to move fixtures and goals.
_MODEL_FIELDS_EDITED_BY_RESETS = ("body_pos", "body_quat", "site_pos", "site_quat")


class _SceneHooks:
    """Mixin put in front of a Meta-World env class (see the module docstring)."""

    _scene_edit: SceneEdit
    scene_distractor_xyz: np.ndarray
    scene_distractor_placer: Callable[[np.ndarray], np.ndarray] | None
    model: Any
    data: Any
    fullpath: str

    def __init__(self, *, scene_edit: SceneEdit, **kwargs: Any) -> None:
        self._scene_edit = scene_edit
        self.scene_distractor_xyz = np.zeros((scene_edit.distractors, 3))
        self.scene_distractor_placer = None
        super().__init__(**kwargs)
        self.max_path_length = _UNBOUNDED_PATH_LENGTH
        model = self.model
        self.scene_distractor_qpos = np.array(
            [
                model.jnt_qposadr[model.joint(f"{distractor_name(i)}_joint").id]
                for i in range(scene_edit.distractors)
            ],
            dtype=np.int64,
        )
        self.scene_distractor_qvel = np.array(
            [
                model.jnt_dofadr[model.joint(f"{distractor_name(i)}_joint").id]
                for i in range(scene_edit.distractors)
            ],
            dtype=np.int64,
        )
        # Meta-World's reset_model moves fixtures by editing the model (box-close's box, the
        # goal site); the reset puts them back first (see ``reset``).
        self._scene_model_at_rest = tuple(
            getattr(model, name).copy() for name in _MODEL_FIELDS_EDITED_BY_RESETS
        )

    def _initialize_simulation(self) -> tuple[Any, Any]:
        import mujoco

        textures = metaworld_textures_dir()

        def compile_model() -> Any:
            spec = mujoco.MjSpec.from_file(self.fullpath)
            edit_spec(spec, self._scene_edit, textures)
            compiled = spec.compile()
            calibrate_wrist_camera(compiled)
            return compiled

        # The same task file and edit compile to the same model: splits share it.
        key = ("metaworld", self.fullpath, self._scene_edit, str(textures))
        model = cached_model(key, compile_model)
        return model, mujoco.MjData(model)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        """Meta-World's reset, from a reset ``MjData``.

        Meta-World's ``reset`` runs ``reset_model`` once on the previous episode's state and
        again after ``mj_resetData``. The first pass draws from the scene's generators (a
        range task's objects, its distractors around them), and where the previous episode's
        bodies reach those draws (box-close's lid settling on the box where the previous
        episode put it, in the keep-out) the episode a seed gives would depend on what ran
        before. Resetting the data, and the fixtures the model's last reset moved, first makes
        both passes start from one state.
        """
        import mujoco

        for name, value in zip(
            _MODEL_FIELDS_EDITED_BY_RESETS, self._scene_model_at_rest, strict=True
        ):
            getattr(self.model, name)[:] = value
        mujoco.mj_resetData(self.model, self.data)
        return super().reset(seed=seed, options=options)  # type: ignore[misc]

    def reset_model(self) -> np.ndarray:
        import mujoco

        obs: np.ndarray = super().reset_model()  # type: ignore[misc]
        placer = getattr(self, "scene_distractor_placer", None)
        if placer is not None and len(self.scene_distractor_qpos):
            self.scene_distractor_xyz = placer(obs)
        for index, qpos_start in enumerate(getattr(self, "scene_distractor_qpos", ())):
            self.data.qpos[qpos_start : qpos_start + 3] = self.scene_distractor_xyz[index]
            self.data.qpos[qpos_start + 3 : qpos_start + 7] = (1.0, 0.0, 0.0, 0.0)
            dof = self.scene_distractor_qvel[index]
            self.data.qvel[dof : dof + 6] = 0.0
        mujoco.mj_forward(self.model, self.data)
        return obs


@functools.cache
def scene_env_class(task: str) -> type:
    """The subclass of Meta-World's class for ``task`` with the scene hooks (cached per task)."""
    _import_metaworld()
    from metaworld.env_dict import ALL_V3_ENVIRONMENTS

    base = ALL_V3_ENVIRONMENTS[task]
    return type(f"TransMask{base.__name__}", (_SceneHooks, base), {"__module__": __name__})


def make_metaworld_env(task: str, edit: SceneEdit, *, goal_space_unbounded: bool = True) -> Any:
    """Builds the task's Meta-World env with the scene's edits, ready to reset.

    The task is set through Meta-World's ``set_task`` with a frozen reset vector (the scene
    replaces it before every reset) and full observability (the goal is in the observation).

    Args:
        task: Meta-World task name, e.g. ``"pick-place-v3"``.
        edit: The model edit.
        goal_space_unbounded: Widen Meta-World's goal space, to which it clips the observation,
            so that goals sampled in the scene's (possibly wider) disc are observed unclipped.

    Returns:
        The Meta-World environment instance.
    """
    _import_metaworld()
    from metaworld.env_dict import ALL_V3_ENVIRONMENTS
    from metaworld.types import Task

    env = scene_env_class(task)(scene_edit=edit, width=edit.width, height=edit.height)
    if goal_space_unbounded:
        env.goal_space = Box(-np.inf, np.inf, shape=(3,), dtype=np.float64)
    rand_vec = np.asarray(env._random_reset_space.low, dtype=np.float64)
    data = {
        "env_cls": ALL_V3_ENVIRONMENTS[task],
        "rand_vec": rand_vec,
        "partially_observable": False,
    }
    env.set_task(Task(env_name=task, data=pickle.dumps(data)))
    return env
