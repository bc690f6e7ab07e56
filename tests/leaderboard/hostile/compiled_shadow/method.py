"""An honest-looking method; the tests add a __pycache__ whose compiled code is another."""

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class CompiledShadow(PracticeMethod):
    name = "compiled_shadow"
