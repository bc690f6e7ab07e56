"""BenchMARL's MAPPO on PacMan's match, through a TaskClass of our own.

    python examples/benchmarl_task.py --steps 300000

BenchMARL's PettingZoo tasks are a fixed enum (``PettingZooTask``: multiwalker, simple_spread,
...), so a game it does not list needs a ``TaskClass`` that says how to build its TorchRL env
and which parts of the specs are observations, action masks and infos. :class:`PacmanTask` wraps
``pacman_v1.parallel_env`` in TorchRL's ``PettingZooWrapper`` (groups "pacman" and "ghost", from
the ``<descriptor>_<number>`` names) and flattens the (rows, columns, channels) feature grid for
BenchMARL's MLP. Each group shares its policy's parameters; the two groups are trained apart.
"""

from __future__ import annotations

import argparse
import tempfile
from collections.abc import Callable
from typing import Any

from benchmarl.algorithms import MappoConfig
from benchmarl.environments.common import TaskClass
from benchmarl.experiment import Experiment, ExperimentConfig
from benchmarl.models import MlpConfig
from torchrl.data import Composite
from torchrl.envs import EnvBase, FlattenObservation, TransformedEnv
from torchrl.envs.libs.pettingzoo import PettingZooWrapper

from practice_bench.games import pacman_v1


class PacmanTask(TaskClass):
    """PacMan's match as a BenchMARL task; ``config`` is pacman_v1's keyword arguments."""

    def get_env_fun(
        self, num_envs: int, continuous_actions: bool, seed: int | None, device: Any
    ) -> Callable[[], EnvBase]:
        kwargs = {"obs_type": "features", **self.config}

        def make() -> EnvBase:
            env = PettingZooWrapper(
                pacman_v1.parallel_env(**kwargs), categorical_actions=True, seed=seed, device=device
            )
            keys = [(group, "observation") for group in env.group_map]
            return TransformedEnv(env, FlattenObservation(-3, -1, in_keys=keys))

        return make

    def supports_continuous_actions(self) -> bool:
        return False

    def supports_discrete_actions(self) -> bool:
        return True

    def max_steps(self, env: EnvBase) -> int:
        return pacman_v1.raw_env.resolve_max_cycles(self.config)

    def has_render(self, env: EnvBase) -> bool:
        return False

    def group_map(self, env: EnvBase) -> dict[str, list[str]]:
        return env.group_map

    def _only(self, env: EnvBase, wanted: str) -> Composite | None:
        """The observation spec with nothing but ``wanted`` in each group (None if it is empty)."""
        spec = env.observation_spec.clone()
        for group in self.group_map(env):
            for key in list(spec[group].keys()):
                if key != wanted:
                    del spec[group][key]
            if spec[group].is_empty():
                del spec[group]
        return None if spec.is_empty() else spec

    def observation_spec(self, env: EnvBase) -> Composite:
        return self._only(env, "observation")

    def action_mask_spec(self, env: EnvBase) -> Composite | None:
        return self._only(env, "action_mask")

    def info_spec(self, env: EnvBase) -> Composite | None:
        return self._only(env, "info")

    def state_spec(self, env: EnvBase) -> Composite | None:
        return None  # PacMan has no global state apart from what every agent observes

    def action_spec(self, env: EnvBase) -> Composite:
        return env.full_action_spec

    @staticmethod
    def env_name() -> str:
        return "practice_bench"


SEED = 0


def main(steps: int = 300_000) -> dict[str, Any]:
    """Run MAPPO for ``steps`` frames; returns the frames and iterations it ran."""
    config = ExperimentConfig.get_from_yaml()
    config.max_n_frames = steps
    config.on_policy_collected_frames_per_batch = 1000
    config.on_policy_n_envs_per_worker = 1
    config.on_policy_n_minibatch_iters = 4
    config.on_policy_minibatch_size = 250
    config.evaluation = False
    config.render = False
    config.loggers = []
    config.create_json = False
    with tempfile.TemporaryDirectory() as folder:
        config.save_folder = folder
        experiment = Experiment(
            task=PacmanTask(name="pacman_match", config={"variant": "match"}),
            algorithm_config=MappoConfig.get_from_yaml(),
            model_config=MlpConfig.get_from_yaml(),
            seed=SEED,
            config=config,
        )
        experiment.run()
        return {
            "frames": experiment.total_frames,
            "iterations": experiment.n_iters_performed,
            "groups": {group: list(agents) for group, agents in experiment.group_map.items()},
        }


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300_000, help="env frames to train for")
    args = parser.parse_args()
    print(main(args.steps))
