"""Networks see the practice/match flag; rollouts are played exactly to their budget."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from practice_bench.agents.networks import FlaggedMLP, NumpyMLP
from practice_bench.agents.rollout import Rollout, play_episodes
from practice_bench.games import learner_env
from practice_bench.schedule import Budget


def test_the_flag_and_the_bounds_change_the_output() -> None:
    torch.manual_seed(0)
    network = FlaggedMLP(2, 3, (8,), obs_low=[0, 0], obs_high=[7, 1])
    obs = torch.tensor([[3.0, 1.0], [7.0, 0.0]])
    assert not torch.allclose(network(obs, practice=True), network(obs, practice=False))
    # X=7 is the top of its range: the first layer sees +1, exactly as an unscaled net given 1.
    unscaled = FlaggedMLP(2, 3, (8,))
    unscaled.load_state_dict(
        network.state_dict() | {"obs_centre": torch.zeros(2), "obs_half_range": torch.ones(2)}
    )
    assert torch.allclose(network(obs[1:], False), unscaled(torch.tensor([[1.0, -1.0]]), False))
    with pytest.raises(ValueError, match=r"obs must be \[B, 2\]"):
        network(torch.zeros(3), practice=False)
    with pytest.raises(ValueError, match="give both obs_low and obs_high"):
        FlaggedMLP(2, 1, obs_low=[0, 0])


def test_the_numpy_copy_computes_the_same_outputs() -> None:
    torch.manual_seed(1)
    for squash in (None, "tanh"):
        network = FlaggedMLP(2, 2, (16, 16), squash, obs_low=[0, 0], obs_high=[7, 1])
        copy = NumpyMLP(network)
        for obs in ([0.0, 1.0], [5.0, 0.0]):
            for practice in (False, True):
                expected = network(torch.tensor([obs]), practice)[0].detach().numpy()
                assert np.allclose(copy(np.array(obs), practice), expected, atol=1e-6)


def always_right(obs: np.ndarray, practice: bool) -> tuple[int, float]:
    return 1, 0.0


def test_a_step_budget_cuts_the_last_episode_exactly() -> None:
    env = learner_env("corridor", variant="practice")
    episodes = list(play_episodes(env, always_right, Budget(120, "steps"), True, seed=0))
    assert sum(e.steps for e in episodes) == 120 and len(episodes) == 3
    assert all(e.terminals[-1] for e in episodes[:2]) and not episodes[-1].terminals[-1]
    assert all(e.episode_ends[-1] and not e.episode_ends[:-1].any() for e in episodes)
    period = Rollout.concatenate(episodes)
    assert period.steps == 120 and period.episode_ends.sum() == 3 and period.practice
    assert torch.equal(
        period.next_obs[:-1][~period.episode_ends[:-1]], period.obs[1:][~period.episode_ends[:-1]]
    )


def test_an_episode_budget_plays_whole_episodes_and_seeds_the_first() -> None:
    def lengths(seed: int) -> list[int]:
        env = learner_env("corridor")
        return [
            e.steps
            for e in play_episodes(env, always_right, Budget(4, "episodes"), False, seed=seed)
        ]

    assert lengths(3) == lengths(3) and all(45 <= n <= 50 for n in lengths(3))
    env = learner_env("corridor")
    (episode,) = play_episodes(env, always_right, Budget(1, "episodes"), False, seed=0)
    assert episode.episode_returns == (episode.rewards.sum().item(),) and episode.rewards.sum() >= 1


def test_practice_and_match_rollouts_do_not_mix() -> None:
    env = learner_env("corridor")
    (match,) = play_episodes(env, always_right, Budget(1, "episodes"), False, seed=0)
    (practice,) = play_episodes(env, always_right, Budget(1, "episodes"), True, seed=0)
    with pytest.raises(ValueError, match="cannot concatenate practice and match rollouts"):
        Rollout.concatenate([match, practice])
