"""Takes 8 GiB as it is imported: the inspection of method.py had no memory limit."""

from practice_bench.agents.methods import PracticeMethod, register_method

HOARD = bytearray(8 * 1024**3)


@register_method
class InspectionHog(PracticeMethod):
    name = "inspection_hog"
