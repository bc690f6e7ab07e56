"""Pong's rules: small pure functions of numbers (returns, reflections, serves, paddle moves),
and the rules core :class:`PongGame` that plays one episode with them on a pymunk Space.

Each rule is a function, so that it can be tested by hand; what a contact does to the ball is
decided by them, pymunk only detects contacts and integrates motion.

The space is built afresh for every episode (a fresh space with the same setup replays
identically; a copied one does not). pymunk integrates the ball and the kinematic paddles at a
fixed time step and detects contacts; collision handlers (``Space.on_collision``, pymunk 7) apply
the rule functions above and tell pymunk not to resolve the contact itself, so no solver
impulse ever changes the ball's speed. The rules run in ``pre_solve``, on every frame of a
contact, and only ever send the ball away from what it touches: a ball still touching the top
wall when a paddle sends it upwards is sent down again (a ``begin`` handler, called once per
contact, would let it through the wall).
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
import pymunk

from .constants import (
    BALL_RADIUS,
    COURT_HEIGHT,
    COURT_WIDTH,
    DT,
    EDGE_SPEEDUP,
    MAX_RETURN_ANGLE,
    MAX_SERVE_ANGLE,
    OPPONENT_X,
    PADDLE_DIRECTIONS,
    PADDLE_HALF_HEIGHT,
    PADDLE_HALF_WIDTH,
    PADDLE_MAX_Y,
    PADDLE_MIN_Y,
    PADDLE_REACH,
    PADDLE_SPEED,
    PLAYER_X,
    PRACTICE_WALL_X,
    SERVE_SPEED,
    STAY,
    WALL_THICKNESS,
)
from .observation import FeatureDrawer, PixelDrawer
from .policies import ScriptedCPU
from .state import OPPONENT, PLAYER, PongConfig, PongState


def contact_offset(ball_y: float, paddle_y: float) -> float:
    """Where the ball meets a paddle: -1 at its top edge, 0 at its centre, +1 at its bottom edge."""
    return min(1.0, max(-1.0, (ball_y - paddle_y) / PADDLE_REACH))


def paddle_return(ball_y: float, paddle_y: float, outward: float) -> tuple[float, float]:
    """The ball's velocity off a paddle, as in Atari Pong: set by where it meets the paddle.

    Off the centre the ball leaves flat at SERVE_SPEED; towards an edge it leaves steeper (up to
    MAX_RETURN_ANGLE off the very edge, towards the side it was hit with) and faster (up to
    1 + EDGE_SPEEDUP times). The incoming velocity does not matter. ``outward`` is +1.0 for the
    left paddle (the ball leaves rightwards) and -1.0 for the right one.
    """
    offset = contact_offset(ball_y, paddle_y)
    angle = offset * MAX_RETURN_ANGLE
    speed = SERVE_SPEED * (1.0 + EDGE_SPEEDUP * abs(offset))
    return outward * speed * math.cos(angle), speed * math.sin(angle)


def away_from_walls(ball_y: float, vx: float, vy: float) -> tuple[float, float]:
    """A velocity given while the ball touches the top or bottom wall (a return off a paddle's
    end, close to a wall) is reflected off that wall at once, so that it never heads into it."""
    if (ball_y < BALL_RADIUS and vy < 0.0) or (ball_y > COURT_HEIGHT - BALL_RADIUS and vy > 0.0):
        return vx, -vy
    return vx, vy


def reflect_off_horizontal_wall(vx: float, vy: float, downward: bool) -> tuple[float, float]:
    """Mirror reflection off the top wall (``downward=True``: the ball leaves downwards) or the
    bottom wall; the speed is unchanged."""
    return vx, abs(vy) if downward else -abs(vy)


def reflect_off_vertical_wall(vx: float, vy: float, rightward: bool) -> tuple[float, float]:
    """Mirror reflection off the practice wall: the angle of reflection equals the angle of
    incidence wherever the ball hits, and the speed is unchanged (the paper's practice wall)."""
    return abs(vx) if rightward else -abs(vx), vy


def serve(rng: np.random.Generator) -> tuple[float, float, float, float]:
    """A serve from the centre line: (x, y, vx, vy), towards a random side at a random angle.

    The ball starts at a random height in the middle half of the court and leaves at SERVE_SPEED
    within MAX_SERVE_ANGLE of the horizontal.
    """
    y = COURT_HEIGHT * (0.25 + 0.5 * rng.random())
    angle = MAX_SERVE_ANGLE * (2.0 * rng.random() - 1.0)
    side = 1.0 if rng.random() < 0.5 else -1.0
    return (
        COURT_WIDTH / 2,
        y,
        side * SERVE_SPEED * math.cos(angle),
        SERVE_SPEED * math.sin(angle),
    )


def paddle_target(paddle_y: float, action: int, step: float) -> float:
    """Where a paddle's centre is after one decision of ``action``, moving ``step`` units and
    stopping at the walls (paddles stay on court)."""
    target = paddle_y + PADDLE_DIRECTIONS[action] * step
    return min(PADDLE_MAX_Y, max(PADDLE_MIN_Y, target))


# pymunk collision types of the shapes in a Pong space.
BALL, TOP_WALL, BOTTOM_WALL, LEFT_PADDLE, RIGHT_PADDLE, PRACTICE_WALL, LEFT_GOAL, RIGHT_GOAL = (
    range(1, 9)
)
_REACH = 2 * COURT_WIDTH  # walls and goal lines run well past the court, so nothing slips round


class PongGame:
    """One episode of Pong: the :class:`~practice_bench.games.aec_env.Game` of pong_v1.

    ``act`` records an agent's action; ``advance`` plays the decision: it moves the paddles
    (the CPU's too, with opponent="cpu"), runs ``frame_skip`` physics frames, scores points and
    serves again, and sets each agent's reward to its change in score.
    """

    def __init__(self, config: PongConfig, rng: np.random.Generator) -> None:
        self.config = config
        self.agents = config.agents
        self.practice = config.variant == "practice"
        self.rng = rng
        self.cpu: ScriptedCPU | None = None
        if config.opponent == "cpu":
            self.cpu = ScriptedCPU()
            self.cpu.reset(rng.spawn(1)[0])
        self.terminated = False
        self.rewards = dict.fromkeys(self.agents, 0.0)
        self._actions = dict.fromkeys(self.agents, STAY)
        self._decision_seconds = config.frame_skip * DT
        self._goal_crossed: str | None = None  # set by a goal line's handler during a frame
        self.state = PongState(
            ball_x=0.0,
            ball_y=0.0,
            ball_vx=0.0,
            ball_vy=0.0,
            player_y=COURT_HEIGHT / 2,
            opponent_y=COURT_HEIGHT / 2,
            paddle_step=PADDLE_SPEED * self._decision_seconds,
            player_score=0,
            opponent_score=0,
            player_hits=0,
            opponent_hits=0,
            wall_bounces=0,
            rallies=0,
            rally_hits=0,
            longest_rally=0,
            frame=0,
        )
        self._build_space()
        self._serve()
        drawer = PixelDrawer(self.practice) if config.obs_type == "pixels" else FeatureDrawer()
        # The state is updated in place, so observe can be the drawer bound to it: one call less.
        self.observe = functools.partial(drawer.draw, self.state)  # type: ignore[method-assign]

    # -- the space -------------------------------------------------------------------------------

    def _build_space(self) -> None:
        space = pymunk.Space()
        static = space.static_body
        top = -WALL_THICKNESS / 2
        bottom = COURT_HEIGHT + WALL_THICKNESS / 2
        self._add_segment(space, static, (-_REACH, top), (_REACH, top), TOP_WALL)
        self._add_segment(space, static, (-_REACH, bottom), (_REACH, bottom), BOTTOM_WALL)
        # A goal line is crossed when the ball's centre passes x = 0 or x = COURT_WIDTH.
        goal_x = COURT_WIDTH + BALL_RADIUS
        self._add_sensor(space, static, goal_x, RIGHT_GOAL)
        self.ball = pymunk.Body(1.0, float("inf"))  # infinite moment: the ball never spins
        ball_shape = pymunk.Circle(self.ball, BALL_RADIUS)
        ball_shape.collision_type = BALL
        space.add(self.ball, ball_shape)
        self.player_paddle = self._add_paddle(space, PLAYER_X, RIGHT_PADDLE)
        self.opponent_paddle: pymunk.Body | None = None
        if self.practice:
            x = PRACTICE_WALL_X - WALL_THICKNESS / 2
            self._add_segment(space, static, (x, -_REACH), (x, _REACH), PRACTICE_WALL)
            space.on_collision(BALL, PRACTICE_WALL, pre_solve=self._off_practice_wall)
        else:
            self.opponent_paddle = self._add_paddle(space, OPPONENT_X, LEFT_PADDLE)
            self._add_sensor(space, static, -BALL_RADIUS, LEFT_GOAL)
            space.on_collision(BALL, LEFT_PADDLE, pre_solve=self._off_left_paddle)
            space.on_collision(BALL, LEFT_GOAL, begin=self._into_left_goal)
        space.on_collision(BALL, TOP_WALL, pre_solve=self._off_top_wall)
        space.on_collision(BALL, BOTTOM_WALL, pre_solve=self._off_bottom_wall)
        space.on_collision(BALL, RIGHT_PADDLE, pre_solve=self._off_right_paddle)
        space.on_collision(BALL, RIGHT_GOAL, begin=self._into_right_goal)
        self.space = space
        self._step = space.step
        self._player_vy = 0.0  # the paddles' vertical velocities, as last given to pymunk
        self._opponent_vy = 0.0

    @staticmethod
    def _add_segment(
        space: pymunk.Space,
        body: pymunk.Body,
        a: tuple[float, float],
        b: tuple[float, float],
        collision_type: int,
    ) -> None:
        segment = pymunk.Segment(body, a, b, WALL_THICKNESS / 2)
        segment.collision_type = collision_type
        space.add(segment)

    @staticmethod
    def _add_sensor(space: pymunk.Space, body: pymunk.Body, x: float, collision_type: int) -> None:
        """A vertical line that only reports the ball touching it (a goal line)."""
        segment = pymunk.Segment(body, (x, -_REACH), (x, _REACH), 0.0)
        segment.collision_type = collision_type
        segment.sensor = True
        space.add(segment)

    @staticmethod
    def _add_paddle(space: pymunk.Space, x: float, collision_type: int) -> pymunk.Body:
        body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        body.position = (x, COURT_HEIGHT / 2)
        shape = pymunk.Poly.create_box(body, (2 * PADDLE_HALF_WIDTH, 2 * PADDLE_HALF_HEIGHT))
        shape.collision_type = collision_type
        space.add(body, shape)
        return body

    # -- collision handlers: pymunk finds contacts, the rules decide, pymunk resolves nothing ----

    # The ball's velocity changes only here and at serves, where it is also written to the
    # state, so the state's ball_vx and ball_vy are always the body's and never read back.

    def _set_ball_velocity(self, velocity: tuple[float, float]) -> None:
        self.ball.velocity = velocity
        self.state.ball_vx, self.state.ball_vy = velocity

    def _off_top_wall(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        arbiter.process_collision = False
        state = self.state
        self._set_ball_velocity(
            reflect_off_horizontal_wall(state.ball_vx, state.ball_vy, downward=True)
        )

    def _off_bottom_wall(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        arbiter.process_collision = False
        state = self.state
        self._set_ball_velocity(
            reflect_off_horizontal_wall(state.ball_vx, state.ball_vy, downward=False)
        )

    def _off_practice_wall(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        arbiter.process_collision = False
        state = self.state
        if state.ball_vx < 0.0:  # only the first frame of a contact finds the ball incoming
            self._set_ball_velocity(
                reflect_off_vertical_wall(state.ball_vx, state.ball_vy, rightward=True)
            )
            state.wall_bounces += 1
            self._count_return()

    def _off_left_paddle(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        arbiter.process_collision = False
        x, y = self.ball.position
        # Only a ball still in front of the paddle and coming at it is returned; one already
        # past the paddle's centre is lost, whatever it touches on the way out.
        if x > OPPONENT_X and self.state.ball_vx < 0.0:
            paddle_y = self.opponent_paddle.position.y  # type: ignore[union-attr]
            vx, vy = paddle_return(y, paddle_y, outward=1.0)
            self._set_ball_velocity(away_from_walls(y, vx, vy))
            self.state.opponent_hits += 1
            self._count_return()

    def _off_right_paddle(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        arbiter.process_collision = False
        x, y = self.ball.position
        if x < PLAYER_X and self.state.ball_vx > 0.0:
            paddle_y = self.player_paddle.position.y
            vx, vy = paddle_return(y, paddle_y, outward=-1.0)
            self._set_ball_velocity(away_from_walls(y, vx, vy))
            self.state.player_hits += 1
            self._count_return()

    def _count_return(self) -> None:
        state = self.state
        state.rally_hits += 1
        state.longest_rally = max(state.longest_rally, state.rally_hits)

    def _into_left_goal(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        self._goal_crossed = OPPONENT

    def _into_right_goal(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        self._goal_crossed = PLAYER

    # -- one decision ------------------------------------------------------------------------------

    def act(self, agent: str, action: int) -> None:
        self._actions[agent] = action

    def advance(self) -> None:
        if self.terminated:
            return
        state = self.state
        actions = self._actions
        state.player_y, self._player_vy = self._move_paddle(
            self.player_paddle, state.player_y, actions[PLAYER], self._player_vy
        )
        if self.opponent_paddle is not None:
            action = self.cpu(state, OPPONENT) if self.cpu is not None else actions[OPPONENT]
            state.opponent_y, self._opponent_vy = self._move_paddle(
                self.opponent_paddle, state.opponent_y, action, self._opponent_vy
            )
        score_before = state.player_score - state.opponent_score
        step = self._step
        frames = self.config.frame_skip
        for frame in range(frames):
            step(DT)
            if self._goal_crossed is not None:
                self._score_point()
                if self.terminated:
                    # The match ended mid-decision: the paddles stop where they are.
                    state.player_y = self.player_paddle.position.y
                    if self.opponent_paddle is not None:
                        state.opponent_y = self.opponent_paddle.position.y
                    frames = frame + 1
                    break
        state.frame += frames
        state.ball_x, state.ball_y = self.ball.position
        if not self.practice:
            gain = float(state.player_score - state.opponent_score - score_before)
            self.rewards[PLAYER] = gain
            if self.cpu is None:
                self.rewards[OPPONENT] = -gain

    def _move_paddle(
        self, body: pymunk.Body, y: float, action: int, velocity_now: float
    ) -> tuple[float, float]:
        """Give a paddle the constant velocity that takes it from ``y`` to where ``action``
        leads in one decision (stopping at a wall), so pymunk moves it smoothly through the
        frames; return the paddle's new centre and velocity."""
        target = paddle_target(y, action, self.state.paddle_step)
        velocity = (target - y) / self._decision_seconds
        if velocity != velocity_now:
            body.velocity = (0.0, velocity)
        return target, velocity

    def _score_point(self) -> None:
        state = self.state
        if self._goal_crossed == PLAYER:
            state.opponent_score += 1  # the player missed
        else:
            state.player_score += 1
        self._goal_crossed = None
        state.rally_hits = 0
        points_to_win = self.config.points_to_win
        if points_to_win is not None and max(state.player_score, state.opponent_score) >= (
            points_to_win
        ):
            self.terminated = True
            self._place_ball(COURT_WIDTH / 2, COURT_HEIGHT / 2, 0.0, 0.0)
        else:
            self._serve()

    def _serve(self) -> None:
        self._place_ball(*serve(self.rng))
        self.state.rallies += 1

    def _place_ball(self, x: float, y: float, vx: float, vy: float) -> None:
        self.ball.position = (x, y)
        self.state.ball_x, self.state.ball_y = x, y
        self._set_ball_velocity((vx, vy))

    def place(
        self,
        ball: tuple[float, float, float, float] | None = None,
        player_y: float | None = None,
        opponent_y: float | None = None,
    ) -> None:
        """Set up a scene: the ball as (x, y, vx, vy), the paddles' centres (tests, scenarios)."""
        if ball is not None:
            self._place_ball(*ball)
        if player_y is not None:
            self.player_paddle.position = (PLAYER_X, player_y)
            self.state.player_y = player_y
        if opponent_y is not None and self.opponent_paddle is not None:
            self.opponent_paddle.position = (OPPONENT_X, opponent_y)
            self.state.opponent_y = opponent_y

    # -- reading the state -------------------------------------------------------------------------

    def info(self, agent: str) -> dict[str, Any]:
        """Event counts for analysis, from ``agent``'s side of the court."""
        state = self.state
        if self.practice:
            return {
                "hits": state.player_hits,
                "misses": state.opponent_score,
                "rallies": state.rallies,
                "longest_rally": state.longest_rally,
                "wall_bounces": state.wall_bounces,
            }
        if agent == PLAYER:
            return {
                "score": state.player_score,
                "opponent_score": state.opponent_score,
                "hits": state.player_hits,
                "misses": state.opponent_score,
                "rallies": state.rallies,
                "longest_rally": state.longest_rally,
            }
        return {
            "score": state.opponent_score,
            "opponent_score": state.player_score,
            "hits": state.opponent_hits,
            "misses": state.player_score,
            "rallies": state.rallies,
            "longest_rally": state.longest_rally,
        }

    def observe(self, agent: str) -> np.ndarray:  # replaced in __init__ by the obs_type's drawer
        raise NotImplementedError

    def render_rgb(self) -> np.ndarray:
        from .viewer import draw_frame  # late: pygame is imported only when a frame is drawn

        return draw_frame(self.state, self.config)
