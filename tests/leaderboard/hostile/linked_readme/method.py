"""An honest-looking method; the tests make its README.md a link to /etc/shadow."""

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class LinkedReadme(PracticeMethod):
    name = "linked_readme"
