"""The learners' speed and memory: A2C against Stable-Baselines3, and what the meta-gradient costs.

* meta_gradient_rel_error_{features,pixels}: the fast η-gradient (agents/a2c_meta_gradient.py)
  against the double-backward reference on the same practice step, in float64, on random networks
  of the learner's shapes (Pong's 6 features and MLP 64-64; 4 stacked 84x84 frames and the
  paper's conv trunk): the largest difference over η's entries over the reference's largest.
* meta_gradient_grad_cost_ratio_{features,pixels}: the wall time of the whole η-gradient of one
  practice update, given the update and its practice rewards (the outer loss's forward and
  backward on a 1,000-sample replay batch, the JVP on the 80 practice samples, the backward
  through the reward network from its saved forward pass), over one plain forward and backward
  of the extrinsic A2C loss on the same batch, float32 (the floor any method must pay); each the
  fastest of interleaved rounds. ``..._with_reward_forward_...`` adds the practice rewards'
  forward (on the 80 samples, keeping activations), which random_reward computes too; the
  reference's ratio (double backward, its reward forward with a graph included) is shown for
  comparison.
* meta_gradient_step_cost_ratio_{quick_pong,quick_pacman,paper_pong}: a meta_gradient block's wall
  time per env step over random_reward's, same schedule and seed; the second block is timed (the
  first fills the replay buffer). quick: features, the paper's budgets and buffers, 16 copies.
  paper: pixels and the paper's networks, buffer and batch, with the paper's share of practice
  (81% of Pong's steps) on a schedule cut short to fit (matches truncated at 32 steps, 125
  practice steps after each; in the timed block 1,024 match samples are stored and every batch
  has 1,000).
* a2c_vs_sb3_speed_ratio: our A2C's env steps per second, learning included (match_only, one block
  of 16 Pong matches, features), over Stable-Baselines3 A2C's on the same steps: the same
  learner_env, 16 copies (SB3's DummyVecEnv), n_steps 5, the same shared trunk (64-64 ReLU as an
  SB3 features extractor, linear policy and value heads), SB3's TensorFlow-like RMSProp with the
  same settings and the same linear learning-rate decay, one torch thread for both; built outside
  the timing, measured in alternating rounds.
* match_update_ms_{torch,numpy}_quick_{pong,pacman}, match_update_numpy_speedup_quick_{pong,
  pacman}: one A2C match update (returns and the steps, the method's hook included) on the
  windows of a quick match_only run's first blocks (seed 100), torch's path against
  ``numpy_match_updates``' on the same windows, two learners of one seed, alternating rounds,
  medians; one torch thread, one BLAS thread.
* practice_update_ms_{torch,numpy}_quick_{pong,pacman}, practice_update_numpy_speedup_quick_{pong,
  pacman}: the same for one practice update (returns, the gradient and the step whose record a
  meta-gradient differentiates through) on the practice windows and rewards of a quick
  random_reward run, torch's path against ``numpy_practice_updates``'.
* meta_gradient_peak_rss_mb: the peak resident memory of a pixel Pong meta_gradient run with the
  paper's buffer full (12,000 stacked frames: 16 copies play 750-step matches) and batch 1,000,
  measured in a subprocess.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import time
from typing import Any

from . import Figure, at_least, at_most, benchmark

REL_ERROR_TARGET = 1e-5
GRAD_COST_TARGET = 1.5
SB3_TARGET = 1.5
RSS_TARGET_MB = 2048.0
PRACTICE_SAMPLES, REPLAY_SAMPLES = 80, 1000  # one window of 16 copies x 5 steps; the batch


# -- the meta-gradient on random networks --------------------------------------------------------


def _problem(kind: str, dtype: Any, replay: int, seed: int = 0) -> dict[str, Any]:
    """A practice step of the learner's shapes on random data, and a replay batch."""
    import gymnasium
    import numpy as np
    import torch
    from torch.func import functional_call

    from practice_bench.agents.a2c import A2CConfig
    from practice_bench.agents.maths import losses, optimizers, samples
    from practice_bench.agents.maths.returns import discounted_returns
    from practice_bench.agents.networks import ActorCritic, FlaggedNetwork

    torch.manual_seed(seed)
    generator = torch.Generator().manual_seed(seed)
    space: Any
    if kind == "pixels":
        space = gymnasium.spaces.Box(0, 255, (4, 84, 84), np.uint8)

        def observations(count: int) -> torch.Tensor:
            return torch.randint(0, 256, (count, 4, 84, 84), generator=generator, dtype=torch.uint8)
    else:
        space = gymnasium.spaces.Box(-1.0, 1.0, (6,), np.float32)

        def observations(count: int) -> torch.Tensor:
            return (torch.rand(count, 6, generator=generator) * 2 - 1).to(dtype)

    network = ActorCritic(space, 3, (64, 64)).to(dtype)
    reward = FlaggedNetwork(space, 1, (64, 64), squash="tanh").to(dtype)

    def module_forward(params, obs, practice):  # type: ignore[no-untyped-def]
        return functional_call(network, dict(params), (obs, practice))

    forward = network.functional  # what A2C hands the fast form and the floor

    n = PRACTICE_SAMPLES
    obs, next_obs = observations(n), observations(n)
    continues = torch.ones(n, dtype=dtype)
    continues[4::5] = 0  # 16 copies' windows of 5 steps, each cut
    discount = torch.full((n,), 0.99, dtype=dtype)
    bootstrap = torch.randn(n, generator=generator).to(dtype)
    actions = torch.randint(0, 3, (n,), generator=generator)
    params = {name: p.detach() for name, p in network.named_parameters()}
    state = optimizers.RMSPropState(
        {
            name: torch.rand(p.shape, generator=generator).to(dtype) * 1e-3
            for name, p in params.items()
        }
    )
    coefficients = losses.LossCoefficients(0.5, 0.01)
    with torch.no_grad():
        r_t = reward(next_obs, True).squeeze(1)
    returns = discounted_returns(r_t, discount, continues, bootstrap)
    leaves = {name: p.clone().requires_grad_(True) for name, p in params.items()}
    logits, values, saved = network.functional_saving(leaves, obs, True)  # as A2C's update
    loss = losses.a2c_loss(logits, values, actions, returns, coefficients)
    grads = dict(zip(leaves, torch.autograd.grad(loss.total, list(leaves.values())), strict=True))
    step, _ = optimizers.clipped_rmsprop_step(
        params, grads, state, 7e-4, A2CConfig().rmsprop_settings
    )
    match = samples.MatchSamples(
        observations(replay),
        torch.randint(0, 3, (replay,), generator=generator),
        torch.log(torch.rand(replay, generator=generator) * 0.5 + 0.2).to(dtype),
        torch.randn(replay, generator=generator).to(dtype),
    )
    return {
        "forward": forward,
        "jvp": network.functional_jvp,
        "module_forward": module_forward,
        "reward": reward,
        "reward_params": dict(reward.named_parameters()),  # the method keeps them so
        "params": params,
        "state": state,
        "step": step,
        "obs": obs,
        "next_obs": next_obs,
        "actions": actions,
        "discount": discount,
        "continues": continues,
        "bootstrap": bootstrap,
        "saved": saved.detached(),
        "match": match,
        "coefficients": coefficients,
    }


def _practice_samples(problem: dict[str, Any], r_t: Any) -> Any:
    from practice_bench.agents.maths import samples

    return samples.PracticeSamples(
        problem["obs"],
        problem["actions"],
        r_t,
        problem["discount"],
        problem["continues"],
        problem["bootstrap"],
        saved=problem["saved"],
    )


def _reward_pass(problem: dict[str, Any]) -> tuple[Any, Any]:
    """The practice rewards r_η(s_{t+1}), keeping the activations: what meta_gradient's
    practice_reward computes (random_reward computes the same forward)."""
    import torch

    with torch.no_grad():
        r_t, saved = problem["reward"].functional_saving(
            problem["reward_params"], problem["next_obs"], True
        )
    return r_t.squeeze(1), saved


def _eta_gradient(problem: dict[str, Any], reward_pass: tuple[Any, Any]) -> tuple[Any, ...]:
    """What meta_gradient adds to a practice update (agents/methods/meta_gradient.py):
    ∂L^ex/∂r_t, then the reward network's backward from the saved pass."""
    from practice_bench.agents.maths import a2c_meta_gradient as amg
    from practice_bench.agents.methods.meta_gradient import through_saved_pass

    r_t, saved = reward_pass
    weights, _ = amg.a2c_reward_gradient(
        problem["forward"],
        problem["step"],
        _practice_samples(problem, r_t),
        problem["match"],
        problem["coefficients"],
        problem["jvp"],
    )
    return through_saved_pass(problem["reward"], problem["reward_params"], saved, weights)


def _fast(problem: dict[str, Any]) -> tuple[Any, ...]:
    return _eta_gradient(problem, _reward_pass(problem))


def _reference(problem: dict[str, Any]) -> tuple[Any, ...]:
    from practice_bench.agents.a2c import A2CConfig
    from practice_bench.agents.maths import a2c_meta_gradient as amg

    return amg.reference_a2c_meta_gradient(
        problem["module_forward"],
        problem["params"],
        problem["state"],
        7e-4,
        A2CConfig().rmsprop_settings,
        _practice_samples(problem, problem["reward"](problem["next_obs"], True).squeeze(1)),
        problem["match"],
        problem["coefficients"],
        list(problem["reward"].parameters()),
    )


def _floor(problem: dict[str, Any]) -> None:
    from practice_bench.agents.maths import a2c_meta_gradient as amg

    amg.outer_gradient(
        problem["forward"], problem["step"].params_after, problem["match"], problem["coefficients"]
    )


def _timed(fn: Any, *args: Any) -> float:
    start = time.perf_counter()
    fn(*args)
    return time.perf_counter() - start


@benchmark("meta_gradient_maths")
def meta_gradient_maths(seconds: float) -> list[Figure]:
    import torch

    from practice_bench.threads import set_torch_threads

    set_torch_threads()
    figures = []
    for kind in ("features", "pixels"):
        # float64: does the fast form compute the reference's gradient?
        exact = _problem(kind, torch.float64, replay=200 if kind == "pixels" else REPLAY_SAMPLES)
        fast, reference = _fast(exact), _reference(exact)
        scale = max(r.abs().max().item() for r in reference)
        error = max((f - r).abs().max().item() for f, r in zip(fast, reference, strict=True))
        figures.append(
            at_most(
                f"meta_gradient_rel_error_{kind}",
                error / scale,
                REL_ERROR_TARGET,
                "relative",
                "(float64)",
            )
        )
        # float32: what it costs against the floor, in alternating rounds.
        problem = _problem(kind, torch.float32, replay=REPLAY_SAMPLES)
        reward_pass = _reward_pass(problem)
        for fn in (_fast, _floor):
            fn(problem)  # warm up
        eta_times: list[float] = []
        fast_times: list[float] = []
        floor_times: list[float] = []
        deadline = time.perf_counter() + seconds
        while len(eta_times) < 3 or time.perf_counter() < deadline:
            eta_times.append(_timed(_eta_gradient, problem, reward_pass))
            floor_times.append(_timed(_floor, problem))
            fast_times.append(_timed(_fast, problem))
            floor_times.append(_timed(_floor, problem))
        reference_time = min(_timed(_reference, problem) for _ in range(2))
        # The fastest of the rounds, as timeit reports: a shared machine's noise only adds.
        floor = min(floor_times)
        figures.append(
            at_most(
                f"meta_gradient_grad_cost_ratio_{kind}",
                min(eta_times) / floor,
                GRAD_COST_TARGET,
                "ratio",
                "x one fwd+bwd of L^ex",
            )
        )
        figures.append(
            Figure(
                f"meta_gradient_grad_cost_ratio_with_reward_forward_{kind}",
                min(fast_times) / floor,
                "ratio",
                note="and the practice rewards' forward, which random_reward pays too",
            )
        )
        figures.append(
            Figure(
                f"meta_gradient_reference_cost_ratio_{kind}",
                reference_time / floor,
                "ratio",
                note=f"double backward; floor {floor * 1e3:.3g} ms on {REPLAY_SAMPLES} samples",
            )
        )
    return figures


# -- what the method costs in a run --------------------------------------------------------------


def _block_seconds_per_step(config: Any, timed_block: int) -> float:
    from practice_bench.training import Session

    session = Session(config)
    try:
        for block in range(timed_block):
            session.play_block(block)
        steps_before = session.env_steps
        start = time.perf_counter()
        session.play_block(timed_block)
        return (time.perf_counter() - start) / (session.env_steps - steps_before)
    finally:
        session.close()


def _features(schedule: Any) -> Any:
    from practice_bench.schedule import EnvConfig

    match, practice = schedule.match_env, schedule.practice_env
    return schedule.replace(
        match_env=EnvConfig(match.game, {**dict(match.kwargs), "obs_type": "features"}),
        practice_env=EnvConfig(practice.game, {**dict(practice.kwargs), "obs_type": "features"}),
    )


def _step_cost_settings() -> dict[str, tuple[Any, int]]:
    from practice_bench.schedule import Budget, EnvConfig
    from practice_bench.suites import paper_schedule

    pong = paper_schedule("pong", 32)
    paper = pong.replace(
        match_env=EnvConfig("pong", {**dict(pong.match_env.kwargs), "max_cycles": 32}),
        practice_after=Budget(125, "steps"),
    )
    # The first block is played untimed: it fills the replay buffer and pays torch's first calls.
    return {
        "quick_pong": (_features(paper_schedule("pong", 32)), 1),
        "quick_pacman": (_features(paper_schedule("pacman", 32)), 1),
        "paper_pong": (paper, 1),
    }


@benchmark("meta_gradient_cost")
def meta_gradient_cost(seconds: float) -> list[Figure]:
    from practice_bench.training import RunConfig

    figures = []
    for name, (schedule, timed_block) in _step_cost_settings().items():
        costs: dict[str, list[float]] = {"meta_gradient": [], "random_reward": []}
        rounds = max(1, int(seconds)) if name == "quick_pacman" else 1  # Pong's blocks are long
        for _ in range(rounds):  # alternating rounds spread the machine's noise over both
            for method in costs:
                config = RunConfig(schedule, method, 0)
                costs[method].append(_block_seconds_per_step(config, timed_block))
        meta, plain = (statistics.median(costs[m]) for m in ("meta_gradient", "random_reward"))
        figures.append(
            Figure(
                f"meta_gradient_step_cost_ratio_{name}",
                meta / plain,
                "ratio",
                note=f"x random_reward's {plain * 1e6:.3g} us/step",
            )
        )
    return figures


# -- A2C against Stable-Baselines3 --------------------------------------------------------------


def _sb3_model() -> Any:
    import numpy as np
    import torch
    from stable_baselines3 import A2C as SB3A2C
    from stable_baselines3.common.sb2_compat.rmsprop_tf_like import RMSpropTFLike
    from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
    from stable_baselines3.common.vec_env import DummyVecEnv
    from torch import nn

    from practice_bench.games import learner_env

    class Trunk(BaseFeaturesExtractor):  # our MLP trunk: 64-64 ReLU, shared by both heads
        def __init__(self, space: Any) -> None:
            super().__init__(space, 64)
            self.layers = nn.Sequential(
                nn.Flatten(), nn.Linear(int(np.prod(space.shape)), 64), nn.ReLU(),
                nn.Linear(64, 64), nn.ReLU(),
            )  # fmt: skip

        def forward(self, obs: torch.Tensor) -> torch.Tensor:
            return self.layers(obs)

    envs = DummyVecEnv(
        [lambda: learner_env("pong", variant="match", obs_type="features") for _ in range(16)]
    )
    return SB3A2C(
        "MlpPolicy",
        envs,
        learning_rate=lambda remaining: 7e-4 * remaining,
        n_steps=5,
        gamma=0.99,
        gae_lambda=1.0,
        ent_coef=0.01,
        vf_coef=0.5,
        max_grad_norm=0.5,
        seed=0,
        device="cpu",
        policy_kwargs={
            "features_extractor_class": Trunk,
            "net_arch": [],
            "optimizer_class": RMSpropTFLike,
            "optimizer_kwargs": {"alpha": 0.99, "eps": 1e-5, "weight_decay": 0},
        },
    )


@benchmark("a2c_speed")
def a2c_speed(seconds: float) -> list[Figure]:
    import warnings

    from practice_bench.schedule import EnvConfig, Schedule
    from practice_bench.threads import set_torch_threads
    from practice_bench.training import RunConfig, Session

    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        return [Figure("a2c_vs_sb3_speed_ratio", None, "ratio", note="stable-baselines3 missing")]
    schedule = Schedule(
        EnvConfig("pong", {"variant": "match", "obs_type": "features"}),
        EnvConfig("pong", {"variant": "practice", "obs_type": "features"}),
        matches=16,
    )
    ours, theirs = [], []
    for round_index in range(max(2, int(seconds * 1.5))):
        session = Session(RunConfig(schedule, "match_only", round_index))
        start = time.perf_counter()
        session.play_block(0)
        elapsed = time.perf_counter() - start
        steps = session.env_steps
        session.close()
        ours.append(steps / elapsed)
        set_torch_threads()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # SB3's notes on CPU use and env checks
            model = _sb3_model()
            start = time.perf_counter()
            model.learn(total_timesteps=steps)
            theirs.append(model.num_timesteps / (time.perf_counter() - start))
        model.env.close()
    rate, anchor = statistics.median(ours), statistics.median(theirs)
    return [
        Figure("a2c_steps_per_s", rate, "steps/s", note="match_only, Pong features, 16 copies"),
        Figure("sb3_a2c_steps_per_s", anchor, "steps/s", note="same env, network, steps"),
        at_least("a2c_vs_sb3_speed_ratio", rate / anchor, SB3_TARGET, "ratio", "x SB3 A2C"),
    ]


# -- the two update paths: torch's and numpy's -------------------------------------------------

UPDATE_WINDOWS = 200  # windows each path updates on in a round


def _windows(game: str, method: str, kind: str) -> tuple[Any, list[tuple[Any, ...]]]:
    """A quick ``method`` session of ``game`` (seed 100) and the arguments of its learner's
    first UPDATE_WINDOWS ``kind`` updates ("match" or "practice"), as the learner got them."""
    from practice_bench.runner import make_run_config
    from practice_bench.suites.quick import suite
    from practice_bench.training import Session

    session = Session(make_run_config(suite().entry(game), method, 100))
    learner, calls = session.learner, []
    name = f"{kind}_update"
    update = getattr(learner, name)

    def keep(*args: Any) -> Any:
        calls.append(args)
        return update(*args)

    setattr(learner, name, keep)
    block = 0
    while len(calls) < UPDATE_WINDOWS:
        session.play_block(block)
        block += 1
    setattr(learner, name, update)
    return session, calls[:UPDATE_WINDOWS]


def _update_paths(kind: str, method: str, option: str, seconds: float) -> list[Figure]:
    """Milliseconds a ``kind`` update of each path (torch's; ``option`` on) on the same windows
    of quick Pong and PacMan, two learners of one seed, alternating rounds, medians."""
    import dataclasses

    from threadpoolctl import threadpool_limits

    from practice_bench.agents.a2c import a2c_from_env
    from practice_bench.threads import set_torch_threads

    set_torch_threads()
    figures = []
    with threadpool_limits(1):  # as a run process's BLAS
        for game in ("pong", "pacman"):
            session, calls = _windows(game, method, kind)
            torch_path = session.learner
            config = dataclasses.replace(torch_path.config, **{option: True})
            numpy_path = a2c_from_env(session.match_env, config)
            numpy_path.network.load_state_dict(torch_path.network.state_dict())
            times: dict[str, list[float]] = {"torch": [], "numpy": []}
            for _ in range(max(2, int(seconds))):
                for name, learner in (("torch", torch_path), ("numpy", numpy_path)):
                    session.method.learner = learner
                    update = getattr(learner, f"{kind}_update")
                    start = time.perf_counter()
                    for args in calls:
                        update(*args)
                    times[name].append(1e3 * (time.perf_counter() - start) / len(calls))
            session.close()
            torch_ms, numpy_ms = (statistics.median(times[name]) for name in ("torch", "numpy"))
            note = f"quick {game} {method}, {calls[0][0].steps} samples a window"
            figures += [
                Figure(f"{kind}_update_ms_torch_quick_{game}", torch_ms, "ms", note=note),
                Figure(f"{kind}_update_ms_numpy_quick_{game}", numpy_ms, "ms", note=note),
                Figure(f"{kind}_update_numpy_speedup_quick_{game}", torch_ms / numpy_ms, "ratio"),
            ]
    return figures


@benchmark("match_update")
def match_update(seconds: float) -> list[Figure]:
    return _update_paths("match", "match_only", "numpy_match_updates", seconds)


@benchmark("practice_update")
def practice_update(seconds: float) -> list[Figure]:
    return _update_paths("practice", "random_reward", "numpy_practice_updates", seconds)


# -- memory ------------------------------------------------------------------------------------

_RSS_CHILD = """
import json, resource
from practice_bench.schedule import Budget, EnvConfig, Schedule
from practice_bench.training import RunConfig, Session
match = {"variant": "match", "obs_type": "pixels", "points_to_win": 1000, "max_cycles": 750}
schedule = Schedule(
    EnvConfig("pong", match), EnvConfig("pong", {"variant": "practice", "obs_type": "pixels"}),
    matches=16, practice_after=Budget(10, "steps"),
)
session = Session(RunConfig(schedule, "meta_gradient", 0))
session.play_block(0)
method = session.method
print(json.dumps({
    "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    "stored": len(method.buffer), "capacity": method.buffer.capacity,
    "batch": method.options.batch_size, "meta_updates": method.meta_updates,
}))
"""


@benchmark("meta_gradient_memory")
def meta_gradient_memory(seconds: float) -> list[Figure]:
    done = subprocess.run(
        [sys.executable, "-c", _RSS_CHILD], capture_output=True, text=True, check=False
    )
    if done.returncode != 0:
        return [Figure("meta_gradient_peak_rss_mb", None, "MB", note=done.stderr[-200:])]
    report = json.loads(done.stdout.strip().splitlines()[-1])
    return [
        at_most(
            "meta_gradient_peak_rss_mb",
            report["peak_rss_mb"],
            RSS_TARGET_MB,
            "MB",
            f"(pixels; {report['stored']:,} of {report['capacity']:,} stored, "
            f"batch {report['batch']:,}, {report['meta_updates']} η steps)",
        )
    ]
