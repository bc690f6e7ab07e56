"""The practice method interface: a new method is one small class, and it runs end to end."""

from __future__ import annotations

import math
from collections import Counter

import pytest
import torch

from practice_bench.agents.methods import (
    METHODS,
    PracticeMethod,
    get_method,
    make_options,
    register_method,
)
from practice_bench.agents.rollout import Rollout
from practice_bench.schedule import paper_schedule
from practice_bench.training import RunConfig, Session, run


class VisitCounts(PracticeMethod):
    """Practise going where practice has rarely been: reward 1 / sqrt(1 + visits of s_{t+1})."""

    name = "visit_counts_test"

    def __init__(self, learner, options=None) -> None:  # type: ignore[no-untyped-def]
        super().__init__(learner, options)
        self.visits: Counter[tuple[float, ...]] = Counter()
        self.calls = Counter[str]()

    def practice_reward(self, practice: Rollout) -> torch.Tensor:
        self.calls["reward"] += 1
        states = [tuple(s) for s in practice.next_obs.tolist()]
        return torch.tensor([1 / math.sqrt(1 + self.visits[s]) for s in states])

    def learn_from_practice(self, practice: Rollout, update) -> None:  # type: ignore[no-untyped-def]
        self.calls["practice"] += 1
        assert practice.practice and practice.steps == sum(practice.episode_lengths)
        self.visits.update(tuple(s) for s in practice.next_obs.tolist())

    def learn_from_match(self, match: Rollout) -> None:
        self.calls["match"] += 1
        assert not match.practice and len(match.episode_returns) == 1


@pytest.fixture
def registered():  # type: ignore[no-untyped-def]
    """Register test methods for one test, and forget them after it."""
    added: list[str] = []

    def register(method: type[PracticeMethod]) -> type[PracticeMethod]:
        register_method(method)
        added.append(method.name)
        return method

    yield register
    for name in added:
        METHODS.pop(name)


def play(config: RunConfig) -> tuple[Session, list]:  # type: ignore[type-arg]
    session = Session(config)
    rows = [session.play_block(i) for i in range(config.schedule.matches)]
    session.close()
    return session, rows


def test_a_new_method_in_one_class_runs_end_to_end(registered) -> None:  # type: ignore[no-untyped-def]
    registered(VisitCounts)
    session, rows = play(RunConfig(paper_schedule("corridor", 4), "visit_counts_test", 0))
    method = session.method
    assert isinstance(method, VisitCounts)
    assert method.calls == {"reward": 4, "practice": 4, "match": 4}  # one practice update a period
    assert sum(method.visits.values()) == sum(r.practice_env_steps for r in rows)
    assert rows[0].practice_reward_max == 1.0  # everything is new in the first period
    assert rows[-1].practice_reward_mean < rows[0].practice_reward_mean  # novelty wears off
    # The same rows come out of the run loop itself, by name.
    again = list(run(RunConfig(paper_schedule("corridor", 4), "visit_counts_test", 0)))
    assert [r.match_return for r in again] == [r.match_return for r in rows]


class LearnedBonus(PracticeMethod):
    """A meta-learned reward with one parameter: r = tanh(b) away from the bin, 1 at it."""

    name = "learned_bonus_test"

    def __init__(self, learner, options=None) -> None:  # type: ignore[no-untyped-def]
        super().__init__(learner, options)
        self.bias = torch.zeros((), requires_grad=True)
        self.pending = []
        self.gradients: list[float] = []

    def practice_reward(self, practice: Rollout) -> torch.Tensor:
        at_bin = (practice.next_obs[:, 0] == 7).float()
        return torch.tanh(self.bias) * (1 - at_bin) + at_bin

    def learn_from_practice(self, practice, update) -> None:  # type: ignore[no-untyped-def]
        self.pending.append(update)

    def learn_from_match(self, match: Rollout) -> None:
        for update in self.pending:
            (grad,) = update.meta_gradient(match, [self.bias])
            self.gradients.append(grad.item())
            with torch.no_grad():
                self.bias -= 0.1 * grad
        self.pending.clear()


def test_a_method_can_learn_its_reward_through_update_meta_gradient(registered) -> None:  # type: ignore[no-untyped-def]
    registered(LearnedBonus)
    session, _ = play(RunConfig(paper_schedule("corridor", 5), "learned_bonus_test", 1))
    assert len(session.method.gradients) == 5 and any(g != 0 for g in session.method.gradients)
    assert session.method.bias.item() != 0


def test_meta_gradient_waits_for_the_next_match_and_previous_uses_the_last() -> None:
    counts = {}
    for samples in ("next", "previous"):
        config = RunConfig(
            paper_schedule("corridor", 3), "meta_gradient", 0, {"match_samples": samples}
        )
        counts[samples] = play(config)[0].method.meta_updates
    # Practice comes before each match: "next" steps η after each of the 3 matches; "previous"
    # has no match before the first practice period, so it steps twice.
    assert counts == {"next": 3, "previous": 2}


def test_meta_gradient_replays_earlier_matches() -> None:
    config = RunConfig(paper_schedule("corridor", 4), "meta_gradient", 0, {"replay_matches": 2})
    session, _ = play(config)
    assert len(session.method.recent_matches) == 3  # the latest match and the 2 before it
    with pytest.raises(ValueError, match="replay_matches=-1 must be an integer >= 0"):
        RunConfig(paper_schedule("corridor"), "meta_gradient", 0, {"replay_matches": -1})


def test_practice_rewards_of_the_wrong_shape_are_refused(registered) -> None:  # type: ignore[no-untyped-def]
    class Scalar(PracticeMethod):
        name = "scalar_test"

        def practice_reward(self, practice: Rollout) -> torch.Tensor:
            return torch.zeros(())

    registered(Scalar)
    with pytest.raises(ValueError, match=r"Scalar.practice_reward returned shape \[\]; expected"):
        next(run(RunConfig(paper_schedule("corridor", 1), "scalar_test", 0)))


def test_registering_checks_the_class() -> None:
    with pytest.raises(TypeError, match="is not a PracticeMethod subclass"):
        register_method(int)  # type: ignore[arg-type]

    class Nameless(PracticeMethod):
        pass

    with pytest.raises(ValueError, match="must be a non-empty identifier"):
        register_method(Nameless)

    class Impostor(PracticeMethod):
        name = "meta_gradient"

    with pytest.raises(ValueError, match="a different method is already registered"):
        register_method(Impostor)


def test_unknown_methods_and_options_list_the_known_ones() -> None:
    with pytest.raises(ValueError, match="unknown method 'nope'; known methods: match_only, "):
        get_method("nope")
    with pytest.raises(
        ValueError, match=r"its options: \['learning_rate', 'match_samples', 'replay_matches'\]"
    ):
        make_options(get_method("meta_gradient"), {"step": 1})
    with pytest.raises(ValueError, match="its options: none"):
        make_options(get_method("random_reward"), {"scale": 2})


def test_the_registered_methods() -> None:
    assert {"match_only", "random_reward", "meta_gradient"} <= set(METHODS)
    assert not get_method("match_only").practises
    assert get_method("random_reward").practises and get_method("meta_gradient").practises
