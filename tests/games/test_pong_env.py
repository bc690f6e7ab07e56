"""pong_v1's arguments, spaces, observations and frames: each argument shows its effect."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pettingzoo
import pytest
from gymnasium.utils.env_checker import check_env

from practice_bench.games import learner_env, pong_v1
from practice_bench.games.pong import constants, observation
from practice_bench.games.pong.constants import (
    COURT_HEIGHT,
    COURT_WIDTH,
    DEFAULT_POINTS_TO_WIN,
    DT,
    MAX_BALL_SPEED,
    PADDLE_MIN_Y,
    SERVE_SPEED,
)
from practice_bench.games.pong.viewer import FRAME_HEIGHT, FRAME_WIDTH, PLAYER_COLOUR

STAY, UP, DOWN = constants.STAY, constants.UP, constants.DOWN


def test_agents_follow_variant_and_opponent() -> None:
    assert pong_v1.raw_env().possible_agents == ["player_0"]
    assert pong_v1.raw_env(opponent="cpu").possible_agents == ["player_0"]
    assert pong_v1.raw_env(opponent="agent").possible_agents == ["player_0", "player_1"]
    assert pong_v1.raw_env(variant="practice").possible_agents == ["player_0"]


def test_obs_type_sets_the_space_and_the_observation() -> None:
    pixels = pong_v1.raw_env()
    features = pong_v1.raw_env(obs_type="features")
    for env in (pixels, features):
        env.reset(seed=0)
        obs = env.observe("player_0")
        assert env.observation_space("player_0").contains(obs)
    # Channels last, as Gymnasium's image spaces (and so SB3's CnnPolicy) expect.
    assert pixels.observation_space("player_0").shape == (84, 84, 1)
    assert (
        pixels.observe("player_0").shape == (84, 84, 1)
        and pixels.observe("player_0").dtype == np.uint8
    )
    assert features.observe("player_0").shape == (6,)
    assert features.observe("player_0").dtype == np.float32


def test_features_are_the_normalised_state_and_mirrored_for_the_opponent() -> None:
    env = pong_v1.raw_env(opponent="agent", obs_type="features")
    env.reset(seed=0)
    env.game.place(ball=(40.0, 90.0, -80.0, 60.0), player_y=30.0, opponent_y=100.0)
    player = env.observe("player_0")
    np.testing.assert_allclose(
        player,
        [40 / COURT_WIDTH, 90 / COURT_HEIGHT, -80 / MAX_BALL_SPEED, 60 / MAX_BALL_SPEED,
         30 / COURT_HEIGHT, 100 / COURT_HEIGHT],
        rtol=1e-6,
    )  # fmt: skip
    opponent = env.observe("player_1")
    np.testing.assert_allclose(
        opponent, [1 - player[0], player[1], -player[2], player[3], player[5], player[4]], 1e-6
    )


def test_practice_features_see_the_wall_as_a_fixed_far_paddle() -> None:
    env = pong_v1.raw_env(variant="practice", obs_type="features")
    env.reset(seed=0)
    for _ in range(30):
        env.step(UP)
    assert env.observe("player_0")[5] == 0.5


def pixels_of(obs: np.ndarray, grey: np.uint8) -> tuple[np.ndarray, np.ndarray]:
    rows, cols = np.nonzero(obs == grey)
    return rows, cols


def test_pixels_draw_the_ball_and_paddles_where_they_are() -> None:
    env = pong_v1.raw_env(opponent="agent")
    env.reset(seed=0)
    env.game.place(ball=(40.0, 90.0, -80.0, 0.0), player_y=30.0, opponent_y=100.0)
    obs = env.observe("player_0")[..., 0]
    rows, cols = pixels_of(obs, observation.BALL_GREY)
    assert 18 <= cols.mean() <= 24 and 60 <= rows.mean() <= 64  # (40, 90) of (160, 128)
    rows, cols = pixels_of(obs, observation.OWN_GREY)
    assert cols.min() > 70 and abs(rows.mean() - (30 + 4) * 84 / 128) < 1.5
    rows, cols = pixels_of(obs, observation.FAR_GREY)
    assert cols.max() < 14 and abs(rows.mean() - (100 + 4) * 84 / 128) < 1.5
    assert (obs[0] == observation.WALL_GREY).all() and (obs[-1] == observation.WALL_GREY).all()
    # The opponent sees the same court mirrored, with its own paddle on the right.
    mirrored = env.observe("player_1")[:, ::-1, 0]
    swapped = obs.copy()
    swapped[obs == observation.OWN_GREY] = observation.FAR_GREY
    swapped[obs == observation.FAR_GREY] = observation.OWN_GREY
    np.testing.assert_array_equal(mirrored, swapped)


def test_practice_pixels_show_the_wall_instead_of_a_paddle() -> None:
    match, practice = pong_v1.raw_env(), pong_v1.raw_env(variant="practice")
    for env in (match, practice):
        env.reset(seed=0)
    wall_column = practice.observe("player_0")[40:44, 6, 0]
    assert (wall_column == observation.FAR_GREY).all()
    assert (practice.observe("player_0")[:, 6, 0] != observation.BACKGROUND).all()
    assert (match.observe("player_0")[:, 6, 0] == observation.BACKGROUND).sum() > 60


def test_frame_skip_sets_the_physics_frames_per_decision() -> None:
    moved = {}
    for frame_skip in (1, 4, 7):
        env = pong_v1.raw_env(variant="practice", obs_type="features", frame_skip=frame_skip)
        env.reset(seed=0)
        env.game.place(ball=(60.0, 60.0, SERVE_SPEED, 0.0))
        env.step(STAY)
        assert env.game.state.frame == frame_skip
        moved[frame_skip] = env.game.state.ball_x - 60.0
        assert env.game.state.paddle_step == pytest.approx(150.0 * frame_skip * DT)
    assert moved[1] == pytest.approx(SERVE_SPEED * DT)
    assert moved[7] == pytest.approx(7 * moved[1]) and moved[4] == pytest.approx(4 * moved[1])


def play_to_the_end(env: pong_v1.raw_env, action: int) -> int:
    """Decisions until the match terminates."""
    for decisions in range(1, 100_000):
        env.step(action)
        if env.terminations["player_0"] or env.truncations["player_0"]:
            return decisions
    raise AssertionError("the match did not end")


def test_points_to_win_sets_the_match_length() -> None:
    finals = {}
    for points_to_win in (1, 4, None):
        env = pong_v1.raw_env(obs_type="features", points_to_win=points_to_win)
        env.reset(seed=2)
        play_to_the_end(env, UP)
        state = env.game.state
        finals[points_to_win] = max(state.player_score, state.opponent_score)
        assert env.terminations["player_0"]
    assert finals == {1: 1, 4: 4, None: DEFAULT_POINTS_TO_WIN}


def test_max_cycles_truncates_a_match() -> None:
    env = pong_v1.raw_env(obs_type="features", max_cycles=33)
    env.reset(seed=0)
    assert play_to_the_end(env, STAY) == 33
    assert env.truncations["player_0"] and not env.terminations["player_0"]


def test_the_opponent_agent_moves_the_left_paddle() -> None:
    env = pong_v1.raw_env(opponent="agent", obs_type="features")
    env.reset(seed=0)
    env.step(STAY)  # player
    env.step(UP)  # opponent
    assert env.game.state.opponent_y == COURT_HEIGHT / 2 - env.game.state.paddle_step
    assert env.game.state.player_y == COURT_HEIGHT / 2
    for _ in range(20):
        env.step(STAY)
        env.step(UP)
    assert env.game.state.opponent_y == PADDLE_MIN_Y  # kept on court
    assert env.game.opponent_paddle.position.y == pytest.approx(PADDLE_MIN_Y)


def test_with_the_cpu_the_left_paddle_moves_by_itself() -> None:
    env = pong_v1.raw_env(obs_type="features")
    env.reset(seed=5)
    heights = set()
    for _ in range(60):
        env.step(STAY)
        heights.add(env.game.state.opponent_y)
    assert len(heights) > 3


def test_rgb_array_draws_the_scene_in_colour_with_the_score() -> None:
    env = pong_v1.raw_env(render_mode="rgb_array", obs_type="features")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (FRAME_HEIGHT, FRAME_WIDTH, 3) and frame.dtype == np.uint8
    assert (frame == PLAYER_COLOUR).all(axis=-1).sum() > 500  # the green player paddle
    env.game.place(ball=(140.0, 100.0, SERVE_SPEED, 0.0), player_y=PADDLE_MIN_Y)
    for _ in range(4):
        env.step(STAY)
    assert env.game.state.opponent_score == 1
    later = env.render()
    score_area = (slice(16, 90), slice(0, FRAME_WIDTH // 2))  # the CPU's score, top left
    assert not np.array_equal(frame[score_area], later[score_area])
    practice = pong_v1.raw_env(variant="practice", render_mode="rgb_array")
    practice.reset(seed=0)
    assert not np.array_equal(practice.render()[:, 40:56], frame[:, 40:56])  # the wall


def test_render_modes_none_and_human() -> None:
    quiet = pong_v1.raw_env()
    quiet.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert quiet.render() is None
    human = pong_v1.raw_env(render_mode="human")
    human.reset(seed=0)  # shows the first frame in a (dummy) window
    assert human._window is not None
    assert human.render() is None
    human.close()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"variant": "tennis"}, r"variant='tennis' is not allowed; choose one of \['match', "),
        ({"opponent": "human"}, r"opponent='human' is not allowed; choose one of \['cpu', "),
        ({"obs_type": "ram"}, r"obs_type='ram' is not allowed; choose one of \['pixels', "),
        ({"frame_skip": 0}, "frame_skip=0 is not allowed; it must be an integer >= 1"),
        ({"frame_skip": -2}, "frame_skip=-2 is not allowed"),
        ({"frame_skip": 2.5}, "frame_skip=2.5 is not allowed"),
        ({"points_to_win": 0}, "points_to_win=0 is not allowed"),
        ({"max_cycles": 0}, "max_cycles=0 is not allowed"),
        ({"render_mode": "ansi"}, "render_mode='ansi' is not allowed"),
        ({"variant": "practice", "opponent": "cpu"}, "opponent='cpu' is not allowed with variant"),
        ({"variant": "practice", "opponent": "agent"}, "leave opponent unset"),
        ({"variant": "practice", "points_to_win": 5}, "points_to_win=5 is not allowed with"),
    ],
)
def test_bad_arguments_name_the_value_and_the_allowed_ones(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        pong_v1.raw_env(**kwargs)
    with pytest.raises(ValueError, match=message):
        pong_v1.env(**kwargs)


@pytest.mark.parametrize("action", [3, -1, 1.5, "1", None])
def test_out_of_range_actions_name_the_allowed_ones(action: object) -> None:
    allowed = r"allowed actions: 0 \(stay\), 1 \(up\), 2 \(down\)"
    for env in (pong_v1.raw_env(), pong_v1.env()):
        env.reset(seed=0)
        with pytest.raises(ValueError, match=f"action {action!r}".replace("(", r"\(") + ".*"):
            env.step(action)
        with pytest.raises(ValueError, match=allowed):
            env.step(action)
    gym_env = learner_env("pong")
    gym_env.reset(seed=0)
    with pytest.raises(ValueError, match=allowed):
        gym_env.step(action)  # type: ignore[arg-type]


def test_numpy_integer_actions_are_accepted() -> None:
    env = pong_v1.raw_env(obs_type="features")
    env.reset(seed=0)
    env.step(np.int64(UP))
    env.step(np.array(UP))
    assert env.game.state.player_y == COURT_HEIGHT / 2 - 2 * env.game.state.paddle_step


def test_learner_env_and_pettingzoo_make_build_pong() -> None:
    env = learner_env("pong_v1", variant="practice", obs_type="features")
    check_env(env, skip_render_check=True)
    aec = pettingzoo.make("aec", "practice_bench/pong-v1", variant="practice")
    aec.reset(seed=0)
    assert aec.agents == ["player_0"]
    par = pettingzoo.make("parallel", "practice_bench/pong-v1", opponent="agent")
    observations_, _ = par.reset(seed=0)
    assert set(observations_) == {"player_0", "player_1"}


def test_training_never_imports_pygame() -> None:
    code = (
        "import sys\n"
        "from practice_bench.games import learner_env\n"
        "for obs_type in ('pixels', 'features'):\n"
        "    env = learner_env('pong', obs_type=obs_type)\n"
        "    env.reset(seed=0)\n"
        "    for _ in range(300):\n"
        "        env.step(1)\n"
        "assert 'pygame' not in sys.modules, 'pygame was imported'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)
