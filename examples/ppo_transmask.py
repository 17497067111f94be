"""PPO with a TransMask features extractor, on the small RL scene (Meta-World reach).

Any SB3 algorithm takes the mask the same way (``SAC``, ``TD3``, ...). The default mask is the
paper's: its dense softmax rows are how a fresh mask in RL starts best (see the RL guide); the
model saves and loads like any SB3 model, with the mask's keywords inside.

Run it with ``uv run python examples/ppo_transmask.py``; ``TRANSMASK_TINY=1`` runs it at a tiny
size (what ``tests/test_examples.py`` does). The region between the ``readme-ppo`` markers is the
README's second snippet.
"""

import os
import tempfile

# region: readme-ppo
import gymnasium as gym
from stable_baselines3 import PPO

import transmask_gym  # noqa: F401  (registers the TransMask/... scenes)
from transmask_gym import TransMask

total_steps, n_steps = 20_000, 2048
# region: tiny
if os.environ.get("TRANSMASK_TINY") == "1":  # as tests/test_examples.py runs it
    total_steps, n_steps = 64, 64
# endregion: tiny
env = gym.make("TransMask/metaworld-reach-v0", distractors=2)
model = PPO(
    "MlpPolicy",
    env,
    n_steps=n_steps,
    seed=0,
    policy_kwargs=dict(features_extractor_class=TransMask),
)
model.learn(total_steps)
print(model.policy.features_extractor.importance())  # per state element, in [0, 1]
# endregion: readme-ppo

with tempfile.TemporaryDirectory() as tmp:
    model.save(f"{tmp}/ppo_transmask")
    loaded = PPO.load(f"{tmp}/ppo_transmask", env=env)
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    loaded_action, _ = loaded.predict(obs, deterministic=True)
    print("the loaded model acts the same:", bool((action == loaded_action).all()))
