"""The method author's facade: what it exports, and that its types say what the learners and
the built-in methods really do."""

from __future__ import annotations

import dataclasses
import inspect
from typing import Annotated, Protocol, get_type_hints

import pytest
import torch
from annotated_types import Gt

import practice_bench.agents.methods as facade
from practice_bench.agents.a2c import A2CPracticeUpdate
from practice_bench.agents.learner_interface import LearnerView
from practice_bench.agents.methods import (
    Learner,
    MethodOptions,
    PracticeMethod,
    PracticeUpdate,
    ReplayPracticeUpdate,
)
from practice_bench.agents.methods.practice_rewards import (
    MonitoredPractice,
    RewardNetworkPractice,
)
from practice_bench.agents.methods.registry import METHODS
from practice_bench.agents.reinforce import ReinforcePracticeUpdate
from practice_bench.suites import paper_schedule
from practice_bench.training import RunConfig, Session


def test_the_facade_exports_what_a_method_needs_and_nothing_else() -> None:
    assert sorted(facade.__all__) == [
        "Learner",
        "MethodOptions",
        "PracticeMethod",
        "PracticeUpdate",
        "ReplayPracticeUpdate",
        "Rollout",
        "register_method",
    ]
    for name in facade.__all__:
        assert getattr(facade, name) is not None
    # Importing the facade registers the built-ins, in the paper's order.
    assert list(METHODS)[:5] == [
        "match_only",
        "extra_matches",
        "random_reward",
        "reward_prediction",
        "meta_gradient",
    ]


def members(protocol: type) -> set[str]:
    """The methods, properties and annotated attributes a Protocol declares (its own and its
    bases')."""
    names: set[str] = set()
    for cls in protocol.__mro__:
        if cls in (Protocol, object, type(protocol)) or not getattr(cls, "_is_protocol", False):
            continue
        names |= {n for n, v in vars(cls).items() if not n.startswith("_") and callable(v)}
        names |= {n for n, v in vars(cls).items() if isinstance(v, property)}
        names |= set(getattr(cls, "__annotations__", {}))
    return names


def test_the_learner_protocol_is_what_a_method_is_given() -> None:
    declared = members(Learner)
    assert {"prepare_observations", "new_network", "progress", "game"} <= declared
    session = Session(RunConfig(paper_schedule("corridor", 1), "random_reward", 0))
    view = session.method.learner
    assert isinstance(view, LearnerView)
    for name in declared:
        assert hasattr(view, name), f"the learner a method is given has no {name}"
    session.close()


@pytest.mark.parametrize(
    ("update", "protocol"),
    [
        (ReinforcePracticeUpdate, PracticeUpdate),
        (A2CPracticeUpdate, PracticeUpdate),
        (A2CPracticeUpdate, ReplayPracticeUpdate),
    ],
)
def test_every_learners_practice_update_offers_what_its_protocol_declares(
    update: type, protocol: type
) -> None:
    declared = members(protocol)
    assert {"meta_gradient", "reward_gradient"} <= declared  # what every method may call
    for name in declared:
        assert hasattr(update, name), f"{update.__name__} has no {name} ({protocol.__name__})"
    # reward_gradient takes the outer loss's choice (what meta_gradient passes) in every learner.
    assert "how" in inspect.signature(update.reward_gradient).parameters


def test_reinforce_refuses_an_outer_loss_it_does_not_have() -> None:
    session = Session(RunConfig(paper_schedule("corridor", 2), "meta_gradient", 0))
    seen: list = []
    method = session.method
    learn = method.learn_from_practice

    def keep(practice, update):  # type: ignore[no-untyped-def]
        seen.append(update)
        learn(practice, update)

    method.learn_from_practice = keep  # type: ignore[method-assign]
    session.play_block(0)
    session.close()
    assert seen
    with pytest.raises(ValueError, match="how='policy' is not allowed: REINFORCE"):
        seen[0].reward_gradient(None, "policy")


def test_method_options_check_their_fields_when_made() -> None:
    @dataclasses.dataclass(frozen=True)
    class Options(MethodOptions):
        step: Annotated[float, Gt(0)] = 0.1

    assert Options(step=0.5).step == 0.5
    with pytest.raises(ValueError, match="step"):
        Options(step=-1.0)
    # Every built-in method's Options derive from it, so a bad value fails where it is given.
    for name, method in METHODS.items():
        assert issubclass(method.Options, MethodOptions), name


def test_the_reward_network_methods_share_a_base_not_each_other() -> None:
    random_reward, meta_gradient = METHODS["random_reward"], METHODS["meta_gradient"]
    assert not issubclass(meta_gradient, random_reward)
    for method in (random_reward, meta_gradient):
        assert issubclass(method, RewardNetworkPractice)
    for name in ("zero_reward", "oracle_reward"):
        assert issubclass(METHODS[name], MonitoredPractice)
        assert not issubclass(METHODS[name], RewardNetworkPractice)
    # Both build the same network from the same draws: meta_gradient's η starts as
    # random_reward's network.
    networks = []
    for name in ("random_reward", "meta_gradient"):
        session = Session(RunConfig(paper_schedule("corridor", 1), name, 0))
        networks.append(dict(session.method.reward_network.named_parameters()))
        session.close()
    assert networks[0].keys() == networks[1].keys()
    for key in networks[0]:
        torch.testing.assert_close(networks[0][key], networks[1][key], rtol=0, atol=0)


def test_a_method_written_against_the_facade_alone_type_checks_its_hooks() -> None:
    hints = get_type_hints(PracticeMethod.learn_from_practice)
    assert hints["update"] is PracticeUpdate
    assert hints["practice"] is facade.Rollout
