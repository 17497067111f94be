"""The diffusion policy: normalisation, horizons, training loss and acting around the U-Net.

- :class:`DiffusionPolicy`: an SB3 ``BasePolicy`` that denoises chunks of actions conditioned on
  the method's features ``z_t`` of the last ``obs_horizon`` observations, and executes them.
- :class:`DiffusionModel`: the trainable network: the method's extractor and the U-Net.
- :func:`build_diffusion_policy`: the head's builder for the heads registry.

Horizon timeline (``T_o = 2`` observed, ``T_p = 16`` predicted, ``T_a = 8`` executed)::

    step:         t-1  t   t+1 ... t+7  t+8 ... t+14
    observations:  o   o                               <- z = M s for each, flattened: condition
    predicted:     a   a   a   ...  a    a  ...  a     <- T_p actions denoised together
    executed:          x   x   ...  x                  <- T_a actions from the current step t,
                                                          then re-plan at t+8

So ``action_horizon <= pred_horizon - obs_horizon + 1``. At an episode's start the history
repeats the first observation.

The extractor (``TransMask``, ``NormalizedFlattenExtractor`` or any other
``BaseFeaturesExtractor``) is applied to every observation step with the same weights, so a mask
is trained by the diffusion loss alone. Observations are normalised by the extractor (its fixed
statistics; min-max to ``[-1, 1]`` by default), actions by the policy (per-dimension min-max of
the demonstrations to ``[-1, 1]``, which DDPM's sample clipping assumes). Training uses diffusers'
``DDPMScheduler`` (epsilon prediction), acting its ``DDIMScheduler`` with ``inference_steps``
steps from seeded noise. The policy keeps an EMA copy of the network (``ema_model``) that acts
and whose extractor is ``features_extractor`` (the one the mask read-out sees) unless
``use_ema`` is false.

Per environment ``j`` the policy keeps the observation history and the queue of planned actions;
``reset_episodes([j])`` forgets both; ``predict`` calls it for the rows its ``episode_start``
flags (the evaluator flags every environment at the first step and each one whose episode just
ended). The
sampling noise of an episode is seeded from ``noise_seed`` and the episode's first observation,
so a rollout is the same whichever environment runs it.
"""

from __future__ import annotations

import copy
import dataclasses
import warnings
import zlib
from collections import deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any, cast

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from transmask_gym._optional import import_optional
from transmask_gym.policies.checkpoint import HeadCheckpointMixin
from transmask_gym.policies.diffusion.config import DiffusionConfig
from transmask_gym.policies.diffusion.unet import ConditionalUnet1D
from transmask_gym.policies.registry import get_head

__all__ = ["DiffusionModel", "DiffusionPolicy", "build_diffusion_policy"]

_MIN_HALF_RANGE = 1e-4


class DiffusionModel(nn.Module):
    """The method's extractor in front of the conditional U-Net (what training updates)."""

    def __init__(self, extractor: BaseFeaturesExtractor, unet: ConditionalUnet1D) -> None:
        super().__init__()
        self.extractor = extractor
        self.unet = unet

    def condition(self, obs_seq: torch.Tensor) -> torch.Tensor:
        """``(batch, T_o, n)`` observations to the ``(batch, T_o * d)`` condition ``[z_t ...]``."""
        batch, horizon = obs_seq.shape[:2]
        features = self.extractor(obs_seq.reshape(batch * horizon, *obs_seq.shape[2:]))
        return features.reshape(batch, -1)

    def forward(
        self, sample: torch.Tensor, steps: torch.Tensor, cond: torch.Tensor
    ) -> torch.Tensor:
        """The U-Net's noise prediction."""
        return self.unet(sample, steps, cond)


def _bounded_box(action_space: spaces.Space) -> spaces.Box:
    if not isinstance(action_space, spaces.Box):
        raise TypeError(
            "The dp head needs a continuous Box action space, got "
            f"{type(action_space).__name__}; discrete actions are not supported."
        )
    if not (np.all(np.isfinite(action_space.low)) and np.all(np.isfinite(action_space.high))):
        raise ValueError(
            "The dp head needs a bounded Box action space (finite low and high): its samples "
            f"are clipped to the bounds. Got low={action_space.low}, high={action_space.high}."
        )
    return action_space


class DiffusionPolicy(HeadCheckpointMixin, BasePolicy):
    """Diffusion policy over action chunks behind any features extractor.

    Args:
        observation_space: The scene's flat Box observation space.
        action_space: A bounded Box action space.
        features_extractor_class: The method's extractor (applied to each observation step).
        features_extractor_kwargs: Its keywords (plain data, saved with the policy).
        diffusion: :class:`DiffusionConfig` fields (plain data, saved with the policy).
        normalize_images: SB3's flag (images are not supported here; kept for SB3's loader).

    Raises:
        TypeError: If the action space is not a Box.
        ValueError: If it is unbounded, or ``diffusion`` does not make a valid config.
    """

    head_name = "dp"
    action_low: torch.Tensor
    action_high: torch.Tensor

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        features_extractor_class: type[BaseFeaturesExtractor],
        features_extractor_kwargs: Mapping[str, Any] | None = None,
        diffusion: Mapping[str, Any] | None = None,
        normalize_images: bool = False,
    ) -> None:
        box = _bounded_box(action_space)
        config = get_head("dp").parse_options(dict(diffusion or {}))
        super().__init__(
            observation_space,
            box,
            features_extractor_class=features_extractor_class,
            features_extractor_kwargs=dict(features_extractor_kwargs or {}),
            normalize_images=normalize_images,
        )
        self.config: DiffusionConfig = config
        self.action_dim = int(np.prod(box.shape))
        extractor = self.make_features_extractor()
        unet = ConditionalUnet1D(
            self.action_dim,
            cond_dim=config.obs_horizon * extractor.features_dim,
            down_dims=config.down_dims,
            kernel_size=config.kernel_size,
            n_groups=config.n_groups,
            step_embed_dim=config.step_embed_dim,
        )
        self.model = DiffusionModel(extractor, unet)
        self.ema_model = copy.deepcopy(self.model).requires_grad_(False).eval()
        low = torch.as_tensor(box.low, dtype=torch.float32).reshape(-1)
        high = torch.as_tensor(box.high, dtype=torch.float32).reshape(-1)
        self.register_buffer("action_low", low.clone())
        self.register_buffer("action_high", high.clone())
        schedule = {
            "num_train_timesteps": config.train_steps,
            "beta_schedule": config.beta_schedule,
            "clip_sample": config.clip_sample,
            "prediction_type": "epsilon",
        }
        purpose = "The diffusion-policy head"
        ddpm = import_optional("diffusers.schedulers.scheduling_ddpm", extra="dp", purpose=purpose)
        ddim = import_optional("diffusers.schedulers.scheduling_ddim", extra="dp", purpose=purpose)
        self.train_scheduler = ddpm.DDPMScheduler(**schedule)
        self.inference_scheduler = ddim.DDIMScheduler(**schedule, set_alpha_to_one=True)
        self.inference_scheduler.set_timesteps(config.inference_steps)
        self._histories: list[deque[np.ndarray]] = []
        self._plans: list[deque[np.ndarray]] = []
        self._generators: list[torch.Generator | None] = []
        self._traced: dict[tuple[Any, ...], tuple[tuple[tuple[int, int], ...], Any]] = {}

    # --- parts -------------------------------------------------------------------------------

    @property
    def acting_model(self) -> DiffusionModel:
        """The network that acts: the EMA copy unless ``use_ema`` is false."""
        return self.ema_model if self.config.use_ema else self.model

    @property
    def features_extractor(self) -> BaseFeaturesExtractor:
        """The acting network's extractor (what the mask read-out reads)."""
        return self.acting_model.extractor

    @features_extractor.setter
    def features_extractor(self, value: Any) -> None:
        # SB3's BaseModel.__init__ assigns None; the extractor lives inside the models.
        if value is not None:
            raise AttributeError("The dp head's extractor lives in model / ema_model.")

    @property
    def training_extractor(self) -> BaseFeaturesExtractor:
        """The trained network's extractor (its auxiliary loss is added in training)."""
        return self.model.extractor

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {
            "observation_space": self.observation_space,
            "action_space": self.action_space,
            "features_extractor_class": self.features_extractor_class,
            "features_extractor_kwargs": self.features_extractor_kwargs,
            "diffusion": dataclasses.asdict(self.config),
            "normalize_images": self.normalize_images,
        }

    # --- normalisation -----------------------------------------------------------------------

    def set_action_range(self, low: Sequence[float] | np.ndarray, high: Sequence[float]) -> None:
        """Sets the per-dimension action range mapped to ``[-1, 1]`` (from the demonstrations).

        Raises:
            ValueError: If the shapes do not match the action space or ``low > high``.
        """
        low_t = torch.as_tensor(np.asarray(low, np.float32).reshape(-1))
        high_t = torch.as_tensor(np.asarray(high, np.float32).reshape(-1))
        if low_t.shape != (self.action_dim,) or high_t.shape != (self.action_dim,):
            raise ValueError(
                f"The action range needs {self.action_dim} values per bound, got "
                f"{tuple(low_t.shape)} and {tuple(high_t.shape)}."
            )
        if bool((low_t > high_t).any()):
            raise ValueError("The action range has low > high in some dimension.")
        with torch.no_grad():
            self.action_low.copy_(low_t)
            self.action_high.copy_(high_t)

    def _centre_and_half_range(self) -> tuple[torch.Tensor, torch.Tensor]:
        low, high = self.action_low, self.action_high
        return (high + low) / 2, ((high - low) / 2).clamp_min(_MIN_HALF_RANGE)

    def normalize_actions(self, actions: torch.Tensor) -> torch.Tensor:
        """Actions to ``[-1, 1]`` per dimension."""
        centre, half = self._centre_and_half_range()
        return (actions - centre) / half

    def unnormalize_actions(self, actions: torch.Tensor) -> torch.Tensor:
        """``[-1, 1]`` back to actions."""
        centre, half = self._centre_and_half_range()
        return actions * half + centre

    # --- training ----------------------------------------------------------------------------

    def compute_loss(
        self,
        obs_seq: torch.Tensor,
        action_seq: torch.Tensor,
        generator: torch.Generator | None = None,
    ) -> torch.Tensor:
        """DDPM's epsilon-prediction MSE on a batch of windows.

        Args:
            obs_seq: ``(batch, T_o, n)`` observations.
            action_seq: ``(batch, T_p, m)`` actions (in action units).
            generator: Seeds the noise and the noise levels.
        """
        actions = self.normalize_actions(action_seq)
        # Drawn on the generator's device (CPU by default), then moved: seeded on any device.
        device = generator.device if generator is not None else actions.device
        noise = torch.randn(actions.shape, generator=generator, device=device)
        steps = torch.randint(
            0, self.config.train_steps, (len(actions),), generator=generator, device=device
        )
        noise, steps = noise.to(actions.device), steps.to(actions.device)
        noisy = self.train_scheduler.add_noise(actions, noise, steps)
        prediction = self.model(noisy, steps, self.model.condition(obs_seq))
        return nn.functional.mse_loss(prediction, noise)

    @torch.no_grad()
    def load_ema(self, parameters: Iterable[torch.Tensor]) -> None:
        """Copies EMA parameters (diffusers' ``EMAModel.shadow_params``) into ``ema_model``."""
        # copy_ on the parameters themselves bumps their versions, so cached masks refresh.
        for target, source in zip(self.ema_model.parameters(), parameters, strict=True):
            target.copy_(source)
        for buffer, trained in zip(self.ema_model.buffers(), self.model.buffers(), strict=True):
            buffer.copy_(trained)

    # --- acting ------------------------------------------------------------------------------

    @torch.no_grad()
    def predict_action(self, obs_seq: torch.Tensor, noise: torch.Tensor) -> torch.Tensor:
        """Denoises ``noise`` into ``(batch, T_p, m)`` actions with DDIM, given the history.

        Args:
            obs_seq: ``(batch, T_o, n)`` observations, oldest first.
            noise: ``(batch, T_p, m)`` standard normal starting samples.
        """
        model = self.acting_model
        cond = model.condition(obs_seq)
        sample = noise
        scheduler = self.inference_scheduler
        denoiser = self._denoiser(sample, scheduler.timesteps[0], cond)
        for step in scheduler.timesteps:
            epsilon = denoiser(sample, step, cond)
            sample = scheduler.step(epsilon, step, sample).prev_sample
        return self.unnormalize_actions(sample)

    def _denoiser(
        self, sample: torch.Tensor, step: torch.Tensor, cond: torch.Tensor
    ) -> Callable[..., torch.Tensor]:
        """The acting U-Net, traced and frozen per batch size and weights if configured."""
        unet = self.acting_model.unet
        if not self.config.trace_inference or torch.is_grad_enabled():
            return unet
        weights = tuple((p.data_ptr(), p._version) for p in unet.parameters())
        key = (tuple(sample.shape), str(sample.device), unet.training)
        cached = self._traced.get(key)
        if cached is None or cached[0] != weights:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", torch.jit.TracerWarning)
                # torch marks jit.trace / freeze deprecated; they still run, and are the fast path.
                warnings.simplefilter("ignore", FutureWarning)
                traced = torch.jit.trace(unet, (sample, step, cond), check_trace=False)
                if not unet.training:
                    traced = torch.jit.freeze(traced)
            self._traced[key] = cached = (weights, traced)
        return cached[1]

    def _predict(self, observation: Any, deterministic: bool = False) -> torch.Tensor:
        # SB3's stateless entry point: the first executed action of a plan from a history
        # that repeats ``observation``, with noise from ``noise_seed``.
        obs = torch.as_tensor(observation, dtype=torch.float32)
        obs_seq = obs[:, None].expand(-1, self.config.obs_horizon, *obs.shape[1:])
        generator = torch.Generator().manual_seed(self.config.noise_seed)
        noise = torch.randn(
            (len(obs), self.config.pred_horizon, self.action_dim), generator=generator
        )
        return self.predict_action(obs_seq, noise)[:, self.config.obs_horizon - 1]

    def reset_episodes(self, env_indices: Sequence[int] | None = None) -> None:
        """Forgets the history and planned actions of these environments (all when ``None``)."""
        indices = range(len(self._histories)) if env_indices is None else env_indices
        for j in indices:
            if 0 <= j < len(self._histories):
                self._histories[j].clear()
                self._plans[j].clear()
                self._generators[j] = None

    def _episode_generator(self, j: int) -> torch.Generator:
        generator = self._generators[j]
        if generator is None:
            first = np.ascontiguousarray(self._histories[j][0])
            seed = (self.config.noise_seed * 1_000_003 + zlib.crc32(first.tobytes())) % 2**63
            generator = self._generators[j] = torch.Generator().manual_seed(seed)
        return generator

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """The next action of each environment, re-planning where its queue is empty.

        Args:
            observation: ``(n_envs, n)`` (or ``(n,)``) current observations; row ``j`` is always
                environment ``j``.
            state: Unused (SB3's recurrent state).
            episode_start: Optional ``(n_envs,)`` flags; true rows are reset first.
            deterministic: Unused: DDIM from seeded noise is deterministic.

        Returns:
            ``(actions, None)``: actions clipped to the action space, shaped like the input.

        Raises:
            ValueError: If the observation's shape does not match the observation space.
        """
        obs = np.asarray(observation, dtype=np.float32)
        shape = tuple(self.observation_space.shape or ())
        single = obs.shape == shape
        if single:
            obs = obs[None]
        if obs.shape[1:] != shape:
            raise ValueError(
                f"Expected observations of shape {shape} or (n_envs, *{shape}), got {obs.shape}."
            )
        if len(obs) != len(self._histories):
            horizon = self.config.obs_horizon
            self._histories = [deque(maxlen=horizon) for _ in range(len(obs))]
            self._plans = [deque() for _ in range(len(obs))]
            self._generators = [None] * len(obs)
        if episode_start is not None:
            self.reset_episodes(np.flatnonzero(np.asarray(episode_start)).tolist())
        for j, row in enumerate(obs):
            history = self._histories[j]
            if not history:
                history.extend([row] * self.config.obs_horizon)
            else:
                history.append(row)
        replan = [j for j in range(len(obs)) if not self._plans[j]]
        if replan:
            obs_seq = torch.as_tensor(np.stack([np.stack(self._histories[j]) for j in replan]))
            noise = torch.stack(
                [
                    torch.randn(
                        (self.config.pred_horizon, self.action_dim),
                        generator=self._episode_generator(j),
                    )
                    for j in replan
                ]
            )
            planned = self.predict_action(obs_seq.to(self.device), noise.to(self.device))
            plans = planned.cpu().numpy()
            start = self.config.obs_horizon - 1
            for row_index, j in enumerate(replan):
                self._plans[j].extend(plans[row_index, start : start + self.config.action_horizon])
        actions = np.stack([self._plans[j].popleft() for j in range(len(obs))])
        box = cast(spaces.Box, self.action_space)  # checked in __init__
        actions = np.clip(actions, box.low.reshape(-1), box.high.reshape(-1))
        actions = actions.reshape((len(obs), *box.shape))
        return (actions[0] if single else actions), None


def build_diffusion_policy(
    extractor_class: type[BaseFeaturesExtractor],
    extractor_kwargs: Mapping[str, Any],
    observation_space: spaces.Space,
    action_space: spaces.Space,
    options: Mapping[str, Any],
) -> DiffusionPolicy:
    """The untrained diffusion head behind ``extractor_class``.

    Args:
        extractor_class: The method's features extractor.
        extractor_kwargs: Its keywords (plain data).
        observation_space: The scene's flat Box observation space.
        action_space: A bounded Box action space (its bounds are the initial action range;
            the trainer sets the demonstrations' range).
        options: :class:`DiffusionConfig` fields.
    """
    return DiffusionPolicy(
        observation_space,
        action_space,
        features_extractor_class=extractor_class,
        features_extractor_kwargs=extractor_kwargs,
        diffusion=options,
    )
