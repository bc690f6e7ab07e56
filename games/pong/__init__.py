"""Pong, after Atari Pong and the paper's practice-match Pong: its rules, CPU, drawing and adapter.

The versioned env is ``practice_bench.games.pong_v0`` (its docstring is the manual). Here:
constants.py (geometry, speeds, time step), state.py (the typed state and config), rules.py (pure
rule functions), game.py (one episode on a pymunk Space), cpu.py (the scripted CPU),
observations.py (numpy pixels and features), drawing.py (pygame colour frames), env.py (the AEC
adapter).
"""

from .cpu import ScriptedCPU
from .env import PongEnv
from .game import PongGame
from .state import PongConfig, PongState

__all__ = ["PongConfig", "PongEnv", "PongGame", "PongState", "ScriptedCPU"]
