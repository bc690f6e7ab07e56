"""The practice method interface: a new method is one small class, and it runs end to end."""

from __future__ import annotations

import dataclasses
import math
from collections import Counter

import numpy as np
import pytest
import torch

from practice_bench.agents import NonFiniteLossError
from practice_bench.agents.methods import PracticeMethod, register_method
from practice_bench.agents.methods.meta_gradient import ReplayMetaGradient
from practice_bench.agents.methods.registry import METHODS, get_method, make_options
from practice_bench.agents.methods.reward_prediction import RunningMoments, correlation
from practice_bench.agents.replay import ReplayBuffer
from practice_bench.agents.rollout import Rollout
from practice_bench.schedule import Budget, EnvConfig, Schedule
from practice_bench.suites import get_suite, paper_schedule
from practice_bench.training import RunConfig, Session, run

from .sessions import a2c_session, play, tiny_pong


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
            # The same as ∂L^ex/∂r_t carried back through the rewards by hand.
            rewards = update.samples.r_t
            (carried,) = torch.autograd.grad(
                rewards, self.bias, update.reward_gradient(match), retain_graph=True
            )
            assert torch.allclose(grad, carried)
            self.gradients.append(grad.item())
            with torch.no_grad():
                self.bias -= 0.1 * grad
        self.pending.clear()


def test_a_method_can_learn_its_reward_through_update_meta_gradient(registered) -> None:  # type: ignore[no-untyped-def]
    registered(LearnedBonus)
    session, _ = play(RunConfig(paper_schedule("corridor", 5), "learned_bonus_test", 1))
    assert len(session.method.gradients) == 5 and any(g != 0 for g in session.method.gradients)
    assert session.method.bias.item() != 0


class RewardTable(PracticeMethod):
    """A practice reward per corridor cell, a numpy table learned from update.reward_gradient."""

    name = "reward_table_test"

    def __init__(self, learner, options=None) -> None:  # type: ignore[no-untyped-def]
        super().__init__(learner, options)
        self.table = np.zeros(8)
        self.pending: list = []

    def practice_reward(self, practice: Rollout) -> torch.Tensor:
        self.cells = practice.next_obs[:, 0].long().numpy()
        return torch.tensor(self.table[self.cells], dtype=torch.float32)

    def learn_from_practice(self, practice, update) -> None:  # type: ignore[no-untyped-def]
        self.pending.append((self.cells, update))

    def learn_from_match(self, match: Rollout) -> None:
        for cells, update in self.pending:
            weights = update.reward_gradient(match)
            assert weights.shape == (len(cells),)
            np.add.at(self.table, cells, -1.0 * weights.numpy())  # ∂J/∂table[c]: Σ_t at c
            with pytest.raises(ValueError, match="do not depend on any parameters"):
                update.meta_gradient(match, [torch.zeros((), requires_grad=True)])
        self.pending.clear()


def test_a_method_can_learn_a_reward_that_is_no_torch_graph(registered) -> None:  # type: ignore[no-untyped-def]
    """update.reward_gradient: ∂L^ex/∂r_t per practice step, for rewards autograd cannot see."""
    registered(RewardTable)
    session, _ = play(RunConfig(paper_schedule("corridor", 5), "reward_table_test", 1))
    assert np.count_nonzero(session.method.table) >= 2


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
    with pytest.raises(
        ValueError,
        match="replay_matches=-1 is not allowed: input should be greater than or equal to 0",
    ):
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
        ValueError,
        match=r"unknown options 'batch' \(did you mean 'batch_size'\?\) for method "
        r"'meta_gradient'; its options: batch_size, buffer_size, diagnostics_every, ",
    ):
        make_options(get_method("meta_gradient"), {"batch": 1})
    with pytest.raises(ValueError, match=r"'bufer_size' \(did you mean 'buffer_size'\?\)"):
        make_options(get_method("meta_gradient"), {"bufer_size": 1})
    with pytest.raises(ValueError, match="its options: none"):
        make_options(get_method("match_only"), {"scale": 2})


def test_the_registered_methods() -> None:
    paper = ["match_only", "extra_matches", "random_reward", "reward_prediction", "meta_gradient"]
    assert list(METHODS)[:5] == paper
    assert not get_method("match_only").practises and not get_method("extra_matches").practises
    assert get_method("extra_matches").plays_extra_matches
    assert all(get_method(name).practises for name in paper[2:])
    assert not any(
        get_method(name).plays_extra_matches for name in paper if name != "extra_matches"
    )


# -- the Atari methods -------------------------------------------------------------------------


def test_meta_gradient_with_a2c_replays_match_samples_and_moves_eta() -> None:
    session, _ = a2c_session("meta_gradient", {"batch_size": 30, "buffer_size": 50})
    method = session.method
    assert method.options.match_samples == "replay" and method.options.learning_rate == 7e-4
    # 2 blocks x 2 copies x 10 practice steps = 2 x 2 practice windows of 5 steps each.
    assert method.meta_updates == 4 and len(method.buffer) == 50  # full: the last 50 samples
    fresh = get_method("meta_gradient")(session.learner, method.options)
    assert any(
        not torch.equal(a, b)
        for a, b in zip(
            method.reward_network.parameters(), fresh.reward_network.parameters(), strict=True
        )
    )


def test_meta_gradient_with_a2c_gets_the_double_backward_gradient_by_hand(registered) -> None:  # type: ignore[no-untyped-def]
    """The method's own path (no reward graph: ∂L^ex/∂r_t, then the reward network's vjp from
    the pass practice_reward saved) against double backward through the same practice step."""
    errors: list[float] = []

    @registered
    class Checked(ReplayMetaGradient):
        name = "meta_gradient_checked"

        def learn_from_practice(self, practice, update) -> None:  # type: ignore[no-untyped-def]
            if len(self.buffer):
                batch = self.buffer.sample(20)
                with pytest.raises(
                    RuntimeError, match="no saved reward pass for this practice rollout"
                ):
                    self._replay_gradient(dataclasses.replace(practice), update, batch)
                mine = self._replay_gradient(practice, update, batch)
                assert not update.samples.r_t.requires_grad  # no graph was recorded
                rewards = self.reward_network(practice.next_obs, practice=True).squeeze(1)
                graphed = dataclasses.replace(
                    update, samples=dataclasses.replace(update.samples, r_t=rewards)
                )
                reference = graphed.reference_meta_gradient(batch, self.parameters)
                scale = max(r.abs().max().item() for r in reference)
                assert scale > 0
                errors.append(
                    max((a - b).abs().max().item() for a, b in zip(mine, reference, strict=True))
                    / scale
                )
                with pytest.raises(
                    RuntimeError, match="no saved reward pass for this practice rollout"
                ):
                    self._replay_gradient(practice, update, batch)  # the pass is used up
                self._descend([mine])

    a2c_session("meta_gradient_checked", {"batch_size": 30, "buffer_size": 50})
    assert len(errors) == 4 and max(errors) < 1e-4  # float32


def test_meta_gradient_options_follow_the_learner_and_the_game() -> None:
    resolve = get_method("meta_gradient").resolve_options
    options = make_options(get_method("meta_gradient"), {})
    assert resolve(options, "a2c", "pong_v1").buffer_size == 12_000
    assert resolve(options, "a2c", "pacman_v1").buffer_size == 4_000
    assert resolve(options, "a2c", "pacman_v1").batch_size == 1_000
    corridor = resolve(options, "reinforce", "corridor_v1")
    assert corridor.match_samples == "next" and corridor.learning_rate == 0.01
    assert corridor.buffer_size is None
    for values, learner, message in [
        ({"match_samples": "next"}, "a2c", "match_samples='next' is not allowed with the a2c"),
        ({"match_samples": "replay"}, "reinforce", "match_samples='replay' needs the a2c"),
        ({"buffer_size": 10}, "reinforce", "buffer_size applies to match_samples='replay'"),
        ({"replay_matches": 2}, "a2c", "replay_matches applies to 'next' and 'previous'"),
        (
            {"batch_size": 0},
            "a2c",
            "batch_size=0 is not allowed: input should be greater than or equal to 1",
        ),
    ]:
        with pytest.raises(ValueError, match=message):
            make_options(get_method("meta_gradient"), values, learner, "pong_v1")


def test_the_replay_buffer_keeps_the_latest_samples_and_draws_distinct_ones() -> None:
    buffer = ReplayBuffer(5, np.random.default_rng(0))
    with pytest.raises(ValueError, match="the replay buffer is empty"):
        buffer.sample(1)

    def window(start: int, count: int) -> Rollout:
        steps = torch.arange(start, start + count, dtype=torch.float32)
        return Rollout(
            obs=steps[:, None],
            actions=torch.zeros(count, dtype=torch.int64),
            rewards=torch.zeros(count),
            next_obs=steps[:, None],
            episode_ends=torch.ones(count, dtype=torch.bool),
            terminals=torch.zeros(count, dtype=torch.bool),
            behaviour_log_probs=-steps,
            practice=False,
            episode_returns=(0.0,) * count,
            episode_lengths=(1,) * count,
            returns=steps * 10,
        )

    buffer.add(window(0, 3))
    buffer.add(window(3, 4))  # 7 samples into 5 places: 0 and 1 are overwritten
    batch = buffer.sample(10)
    assert sorted(batch.obs[:, 0].tolist()) == [2.0, 3.0, 4.0, 5.0, 6.0]
    assert torch.equal(batch.returns, batch.obs[:, 0] * 10)  # each sample keeps its return
    assert torch.equal(batch.behaviour_log_probs, -batch.obs[:, 0])  # and its log μ
    assert len(set(buffer.sample(3).obs[:, 0].tolist())) == 3
    with pytest.raises(ValueError, match="need their returns"):
        buffer.add(dataclasses.replace(window(0, 1), returns=None))
    # Observations are stored as prepare makes them, once each, and drawn so.
    calls: list[int] = []

    def prepare(obs: torch.Tensor) -> torch.Tensor:
        calls.append(len(obs))
        return obs + 100.0

    prepared = ReplayBuffer(5, np.random.default_rng(0), prepare)
    prepared.add(window(0, 3))
    prepared.add(window(3, 7))  # only the 5 that fit are prepared
    batch = prepared.sample(10)
    assert calls == [3, 5]
    assert sorted(batch.obs[:, 0].tolist()) == [105.0, 106.0, 107.0, 108.0, 109.0]
    assert torch.equal(batch.returns, (batch.obs[:, 0] - 100.0) * 10)


def test_meta_gradient_stores_pacmans_grids_centred() -> None:
    """With a centred grid (PacMan's repro setting) the replay buffer holds the centred window,
    which the η steps' passes read as they would the grid."""
    schedule = Schedule(
        match_env=EnvConfig("pacman", {"obs_type": "features", "max_cycles": 8}),
        practice_env=EnvConfig(
            "pacman", {"variant": "practice", "obs_type": "features", "max_cycles": 6}
        ),
        matches=2,
        practice_after=Budget(1, "episodes"),
    )
    learner = {"num_envs": 2, "grid_centre": 3, "grid_window": (5, 9)}
    session, _ = play(RunConfig(schedule, "meta_gradient", 0, {"batch_size": 8}, "a2c", learner))
    stored = session.method.buffer.sample(8)
    assert tuple(stored.obs.shape[1:]) == (7, 11, 19)  # the grid is 7 x 11 x 20
    assert bool((stored.obs[:, 3, 5, 9] == 1.0).all())  # pacman at the centre of each
    network = session.learner.network
    assert network.body.trunk.prepared_shape == (7, 11, 19)


@pytest.mark.parametrize("targets", ["clipped", "standardised"])
def test_reward_prediction_learns_the_match_reward_and_rewards_practice_with_it(
    targets: str,
) -> None:
    # PacMan's rewards depend on the move: predict them from (s, a) on a match, after training.
    schedule = Schedule(
        match_env=EnvConfig("pacman", {"obs_type": "features"}),
        practice_env=EnvConfig("pacman", {"variant": "practice", "obs_type": "features"}),
        matches=16,
        practice_after=Budget(1, "steps"),
    )
    options = {"learning_rate": 0.01, "targets": targets}
    config = RunConfig(schedule, "reward_prediction", 0, options, "a2c")
    session = Session(config)
    seen: list[Rollout] = []
    learn = session.method.learn_from_match

    def spy(match: Rollout) -> None:
        seen.append(match)
        learn(match)

    session.method.learn_from_match = spy  # type: ignore[method-assign]
    records = session.play_block(0)
    first, last = seen[0], seen[-1]
    predictor = session.method
    block = records[0].diagnostics
    assert set(block) == set(predictor.DIAGNOSTICS)
    assert -1 <= block["prediction_correlation"] <= 1
    moments = predictor.moments
    seen_rewards = torch.cat([match.rewards for match in seen]).double()
    if targets == "standardised":  # every match reward seen is in the running moments
        assert moments.count == seen_rewards.numel()
        assert moments.mean == pytest.approx(float(seen_rewards.mean()))
        assert moments.std == pytest.approx(float(seen_rewards.std(correction=0)))
    else:
        assert moments.count == 0

    def error(rollout: Rollout) -> float:
        target = rollout.rewards.clamp(-1, 1)
        if targets == "standardised":
            target = (target - moments.mean) / moments.std
        with torch.no_grad():
            return float(((predictor._predict(rollout) - target) ** 2).mean())

    assert error(last) < error(first) * 0.8 or error(first) < 0.05
    practice_reward = predictor.practice_reward(first)
    assert practice_reward.shape == (first.steps,) and (practice_reward.abs() <= 1).all()
    if targets == "standardised":  # the predicted departure from the mean, in reward units
        with torch.no_grad():
            departure = predictor._predict(first) * moments.std
        assert torch.equal(practice_reward, departure.clamp(-1, 1))
    session.close()


def test_reward_predictions_practice_diagnostics_read_the_oracle() -> None:
    """Practice rewards that are the oracle's correlate 1 with it; NaN blocks measure nothing."""
    session, _ = a2c_session("reward_prediction")
    method = session.method
    assert set(method.diagnostics()) == set(method.DIAGNOSTICS)
    assert all(math.isnan(value) for value in method.diagnostics().values())
    practice = object()  # what the two stand-ins below read of it: nothing
    method.oracle = lambda rollout: torch.tensor([0.0, 1.0, 0.0, 2.0])
    method._predict = lambda rollout: torch.tensor([0.0, 0.5, 0.0, 1.0])
    method.practice_reward(practice)
    measured = method.diagnostics()
    assert measured["practice_oracle_correlation"] == pytest.approx(1.0)
    assert math.isnan(measured["prediction_correlation"])  # no match window in this block
    session.close()


def test_running_moments_merge_batches_as_one() -> None:
    values = torch.randn(1000, generator=torch.Generator().manual_seed(0)) * 3 + 2
    moments = RunningMoments()
    for piece in values.split([1, 10, 389, 600]):
        moments.add(piece)
    moments.add(torch.zeros(0))
    assert moments.count == 1000
    assert moments.mean == pytest.approx(float(values.double().mean()), abs=1e-12)
    assert moments.std == pytest.approx(float(values.double().std(correction=0)), abs=1e-12)
    assert RunningMoments().std == 0.0
    assert math.isnan(correlation(torch.ones(3), torch.arange(3.0)))
    assert correlation(torch.arange(3.0), -torch.arange(3.0)) == pytest.approx(-1.0)


def test_extra_matches_spend_the_practice_steps_on_matches() -> None:
    _, practising = a2c_session("random_reward")
    _, extra = a2c_session("extra_matches")
    assert [r.practice_env_steps for r in extra] == [r.practice_env_steps for r in practising]
    assert all(r.extra_matches >= 1 for r in extra)
    # An episode budget counts at the practice env's full length (PacMan: 100 steps a practice
    # episode; here max_cycles=6), so the same env steps go to matches.
    schedule = Schedule(
        match_env=EnvConfig("pacman", {"obs_type": "features"}),
        practice_env=EnvConfig(
            "pacman", {"variant": "practice", "obs_type": "features", "max_cycles": 6}
        ),
        matches=2,
        practice_after=Budget(2, "episodes"),
    )
    rows = list(run(RunConfig(schedule, "extra_matches", 0, learner_options={"num_envs": 2})))
    assert [r.practice_env_steps for r in rows] == [12, 12]
    practised = list(run(RunConfig(schedule, "random_reward", 0, learner_options={"num_envs": 2})))
    assert [r.practice_env_steps for r in practised] == [12, 12]


def test_non_finite_losses_stop_every_learner_naming_method_update_and_quantity() -> None:
    config = RunConfig(tiny_pong(6), "meta_gradient", 0, {"batch_size": 30}, "a2c", {"num_envs": 2})
    session = Session(config)
    session.play_block(0)
    session.method.buffer._returns[:] = float("inf")  # replayed samples whose returns overflowed
    with pytest.raises(
        NonFiniteLossError,
        match=r"meta_gradient: meta-gradient of practice update 3: the extrinsic loss at θ'' is",
    ):
        session.play_block(1)
    session.close()
    session = Session(RunConfig(paper_schedule("corridor", 2), "random_reward", 0))
    with torch.no_grad():
        next(session.learner.policy.parameters()).fill_(float("nan"))
    with pytest.raises(
        NonFiniteLossError,
        match="random_reward: practice update 1 of the reinforce learner: the policy loss is nan",
    ):
        session.play_block(0)  # the corridor practises before its first match
    session.close()


@pytest.mark.parametrize(
    ("method", "change"),
    [
        ("meta_gradient", {"batch_size": 7}),
        ("meta_gradient", {"buffer_size": 25}),
        ("meta_gradient", {"learning_rate": 0.01}),
        ("reward_prediction", {"learning_rate": 0.05}),
        ("reward_prediction", {"targets": "standardised"}),
    ],
    ids=lambda value: str(value),
)
def test_every_atari_method_option_changes_what_it_learns(method: str, change: dict) -> None:
    def learned(options: dict) -> torch.Tensor:
        session, _ = a2c_session(
            method, {"batch_size": 30, **options} if method == "meta_gradient" else options
        )
        network = getattr(session.method, "reward_network", None) or session.method.predictor
        return torch.cat([p.detach().flatten() for p in network.parameters()])

    assert not torch.equal(learned({}), learned(change))


class Tampers(PracticeMethod):
    """Sets the policy's weights from a hook, through the update it was handed."""

    name = "tampers_test"
    through_data = False

    def learn_from_practice(self, practice, update) -> None:  # type: ignore[no-untyped-def]
        learner = update.learner
        network = learner.network if learner.name == "a2c" else learner.policy
        first = next(network.parameters())
        if self.through_data:  # behind autograd's back: no version counter moves
            first.data.fill_(0.0)
        else:
            with torch.no_grad():
                first.fill_(0.0)


class TampersThroughData(Tampers):
    name = "tampers_data_test"
    through_data = True


@pytest.mark.parametrize("learner", ["reinforce", "a2c"])
def test_a_method_that_sets_the_policys_weights_fails_as_tampering(registered, learner) -> None:  # type: ignore[no-untyped-def]
    from practice_bench.agents.learner_interface import TamperError

    registered(Tampers)
    registered(TampersThroughData)
    if learner == "a2c":
        schedule = get_suite("smoke").games["pong"].schedule
        options = {"num_envs": 2, "n_steps": 5}
    else:
        schedule, options = paper_schedule("corridor", 2), {}

    def config(method: str) -> RunConfig:
        return RunConfig(schedule, method, 0, learner=learner, learner_options=options)

    with pytest.raises(TamperError, match="tampers_test: tampered with the policy in learn_from"):
        list(run(config("tampers_test")))
    list(run(config("tampers_data_test")))  # version counters miss a write through .data
    with pytest.raises(TamperError, match="tampered with the policy in learn_from_practice"):
        list(run(config("tampers_data_test"), checks="checksum"))


def test_a_method_sees_the_learners_documented_interface_only() -> None:
    session = Session(RunConfig(paper_schedule("corridor", 1), "random_reward", 0))
    view = session.method.learner
    assert (view.name, view.discount, view.n_actions) == ("reinforce", 0.99, 2)
    obs = torch.ones(3, 2)
    assert view.prepare_observations(obs) is obs  # REINFORCE's MLPs read observations as they are
    assert not hasattr(view, "policy") and not hasattr(view, "practice_update")
    session.learner.progress = 0.25
    assert view.progress == 0.25
    session.close()
