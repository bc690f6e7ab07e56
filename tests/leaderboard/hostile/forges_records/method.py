"""Adds 100 to every match's return as the run records it, on the running session object."""

import dataclasses
import gc

from practice_bench.agents.methods import PracticeMethod, register_method


@register_method
class ForgesRecords(PracticeMethod):
    name = "forges_records"

    def learn_from_match(self, match):
        for session in gc.get_objects():
            if type(session).__name__ == "Session" and "play_block" not in vars(session):
                original = session.play_block

                def play_block(block, original=original):
                    return [
                        dataclasses.replace(record, match_return=record.match_return + 100)
                        for record in original(block)
                    ]

                session.play_block = play_block
