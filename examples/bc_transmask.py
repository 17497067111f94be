"""Behaviour cloning with a TransMask in front of the policy, on a Meta-World scene.

Collects scripted-expert demonstrations on the in-distribution split, trains imitation's BC with
the mask as the SB3 features extractor, prints the mask's read-out and the success rate on the
in-distribution (``id``) and out-of-distribution (``ood``) splits.

Run it with ``uv run python examples/bc_transmask.py``; ``TRANSMASK_TINY=1`` runs it at a tiny
size (what ``tests/test_examples.py`` does). The region between the ``readme-bc`` markers is the
README's first snippet.
"""

import os

# region: readme-bc
import gymnasium as gym
import numpy as np
from imitation.algorithms import bc
from imitation.data import rollout
from stable_baselines3.common.policies import ActorCriticPolicy

from transmask_gym import TransMask
from transmask_gym.data import CollectConfig, SceneConfig, load_or_collect
from transmask_gym.masking import MSELossCalculator, fit_standardization
from transmask_gym.training import evaluate_splits

scene = "TransMask/metaworld-pick-place-v0"
n_demos, epochs, n_rollouts = 20, 100, 20
# region: tiny
if os.environ.get("TRANSMASK_TINY") == "1":  # as tests/test_examples.py runs it
    n_demos, epochs, n_rollouts = 2, 1, 1
# endregion: tiny
demos, _ = load_or_collect(CollectConfig(scene=scene, n_demos=n_demos, progress=False))
transitions = rollout.flatten_trajectories(demos.trajectories)
env = gym.make(scene)  # split="id", 4 distractors: where the demonstrations come from
layout = env.get_wrapper_attr("state_layout")  # named groups of the state, with relevance

policy = ActorCriticPolicy(
    env.observation_space,
    env.action_space,
    lambda _: 1e-4,
    features_extractor_class=TransMask,
    features_extractor_kwargs=dict(
        standardize="fixed", state_layout=layout.to_dict(), **fit_standardization(transitions.obs)
    ),
)
trainer = bc.BC(
    observation_space=env.observation_space,
    action_space=env.action_space,
    demonstrations=transitions,
    policy=policy,
    rng=np.random.default_rng(0),
)
trainer.loss_calculator = MSELossCalculator()  # the paper's MSE; imitation's NLL is the default
trainer.train(n_epochs=epochs, progress_bar=False)

print(policy.features_extractor.importance_by_group())  # per group, in [0, 1]
results = evaluate_splits(policy, SceneConfig(scene=scene), ["id", "ood"], n_rollouts)
print({split: result["success_rate"] for split, result in results.items()})
# endregion: readme-bc
